//! Hot reload: the model file is checked for a new modification time or size every
//! period; a changed file is loaded on a worker thread beside the running model (the
//! control loop never waits for tract's optimiser) and handed over for the swap.

use auv_policy::{Model, ModelError};
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::{Duration, Instant, SystemTime};

/// The file's identity for change detection.
fn stamp(path: &PathBuf) -> Option<(SystemTime, u64)> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.modified().ok()?, m.len()))
}

pub struct Reloader {
    path: PathBuf,
    period: Duration,
    last_check: Instant,
    seen: Option<(SystemTime, u64)>,
    /// A change seen at the last check, loaded once it holds still for a period (a
    /// file being written keeps changing; writing a new file and renaming it over
    /// the old one is atomic and is picked up one period later).
    pending: Option<(SystemTime, u64)>,
    loading: Option<Receiver<Result<Model, ModelError>>>,
}

impl Reloader {
    /// Watches `path`, whose current contents are the running model.
    pub fn new(path: PathBuf, period: Duration) -> Reloader {
        Reloader {
            seen: stamp(&path),
            path,
            period,
            last_check: Instant::now(),
            pending: None,
            loading: None,
        }
    }

    /// A newly loaded model, or why the new file was refused, when one is ready.
    pub fn poll(&mut self) -> Option<Result<Model, ModelError>> {
        if let Some(rx) = &self.loading {
            return match rx.try_recv() {
                Ok(result) => {
                    self.loading = None;
                    Some(result)
                }
                Err(TryRecvError::Empty) => None,
                Err(TryRecvError::Disconnected) => {
                    self.loading = None;
                    None
                }
            };
        }
        if self.last_check.elapsed() < self.period {
            return None;
        }
        self.last_check = Instant::now();
        let now = stamp(&self.path);
        if now.is_none() || now == self.seen {
            self.pending = None;
            return None;
        }
        if self.pending != now {
            self.pending = now;
            return None;
        }
        self.seen = now;
        self.pending = None;
        let (tx, rx) = channel();
        let path = self.path.clone();
        std::thread::spawn(move || {
            let _ = tx.send(Model::load(&path));
        });
        self.loading = Some(rx);
        log::info!(
            "{}: changed, loading it beside the running model",
            self.path.display()
        );
        None
    }
}
