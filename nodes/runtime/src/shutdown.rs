//! Stop requests: SIGINT/SIGTERM, or a call from the node itself, observed both as a
//! flag and as a future the node's loop can await.

use event_listener::Event;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A shared stop flag with async notification; clones see the same flag.
#[derive(Clone, Default)]
pub struct Shutdown {
    inner: Arc<(AtomicBool, Event)>,
}

impl Shutdown {
    /// A flag that SIGINT and SIGTERM set (handled on a background thread).
    pub fn on_signals() -> std::io::Result<Shutdown> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let shutdown = Shutdown::default();
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
        let handle = shutdown.clone();
        std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    log::info!(target: "auv_runtime", "signal {signal} received, shutting down");
                    handle.request();
                }
            })?;
        Ok(shutdown)
    }

    pub fn request(&self) {
        self.inner.0.store(true, Ordering::SeqCst);
        self.inner.1.notify(usize::MAX);
    }

    pub fn is_requested(&self) -> bool {
        self.inner.0.load(Ordering::SeqCst)
    }

    /// Resolves once a stop is requested.
    pub async fn wait(&self) {
        loop {
            if self.is_requested() {
                return;
            }
            let listener = self.inner.1.listen();
            if self.is_requested() {
                return;
            }
            listener.await;
        }
    }

    /// Runs `work` on this thread until it ends or a stop is requested, whichever is
    /// first: every node's loop (`RosNode::run_until_stopped`, and loops that need the
    /// node mutably meanwhile, as bag_record's discovery does).
    pub fn run_until<T>(&self, work: impl Future<Output = T>) -> Option<T> {
        smol::block_on(async move {
            let work = std::pin::pin!(work);
            let stopped = std::pin::pin!(self.wait());
            match futures::future::select(work, stopped).await {
                futures::future::Either::Left((value, _)) => Some(value),
                futures::future::Either::Right(_) => None,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wait_returns_after_request_from_another_thread() {
        let s = Shutdown::default();
        let t = s.clone();
        let h = std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(20));
            t.request();
        });
        smol::block_on(s.wait());
        assert!(s.is_requested());
        h.join().unwrap();
    }

    #[test]
    fn run_until_gives_the_work_s_value_or_none_once_stopped() {
        let s = Shutdown::default();
        assert_eq!(s.run_until(async { 7 }), Some(7));
        s.request();
        assert_eq!(s.run_until(std::future::pending::<u8>()), None);
    }
}
