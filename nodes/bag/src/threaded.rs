//! A [`BagWriter`] on its own thread, so writing (chunk compression, file growth, a
//! flush, a disk busy with something else) never delays taking samples from the
//! middleware. A recorder that stops taking for ~100 ms loses samples: rustdds keeps
//! at most `depth` samples per reader and evicts the oldest, taken or not, without a
//! SAMPLE_LOST status, and a reliable writer is not slowed by a full reader.

use crate::{BagError, BagMetadata, BagWriter, TopicId, TopicSpec};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

enum Command {
    Write {
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: Vec<u8>,
    },
    Flush,
}

/// The writer and the thread that writes what [`ThreadedWriter::write`] queues.
pub struct ThreadedWriter {
    writer: Arc<Mutex<BagWriter>>,
    queue: Option<Sender<Command>>,
    thread: Option<JoinHandle<Result<(), BagError>>>,
}

fn lock(w: &Mutex<BagWriter>) -> MutexGuard<'_, BagWriter> {
    // A panic while holding the lock already ended the thread; its state is still
    // the writer's own, which finish() reports on.
    w.lock().unwrap_or_else(|p| p.into_inner())
}

fn run(writer: &Mutex<BagWriter>, queue: Receiver<Command>) -> Result<(), BagError> {
    for command in queue {
        match command {
            Command::Write {
                topic,
                log_time_ns,
                publish_time_ns,
                data,
            } => lock(writer).write(topic, log_time_ns, publish_time_ns, &data)?,
            Command::Flush => lock(writer).flush()?,
        }
    }
    Ok(())
}

impl ThreadedWriter {
    pub fn new(writer: BagWriter) -> ThreadedWriter {
        let writer = Arc::new(Mutex::new(writer));
        let (queue, commands) = channel();
        let shared = writer.clone();
        let thread = std::thread::Builder::new()
            .name("bag writer".into())
            .spawn(move || run(&shared, commands))
            .expect("spawning the bag writer thread");
        ThreadedWriter {
            writer,
            queue: Some(queue),
            thread: Some(thread),
        }
    }

    pub fn add_topic(&mut self, spec: TopicSpec) -> Result<TopicId, BagError> {
        lock(&self.writer).add_topic(spec)
    }

    /// Queues one message; an error is the writer thread's, from an earlier write.
    pub fn write(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: Vec<u8>,
    ) -> Result<(), BagError> {
        self.send(Command::Write {
            topic,
            log_time_ns,
            publish_time_ns,
            data,
        })
    }

    /// Queues closing the open chunk (see [`BagWriter::flush`]).
    pub fn flush(&mut self) -> Result<(), BagError> {
        self.send(Command::Flush)
    }

    fn send(&mut self, command: Command) -> Result<(), BagError> {
        let sent = self.queue.as_ref().is_some_and(|q| q.send(command).is_ok());
        if sent {
            return Ok(());
        }
        self.queue = None;
        join(self.thread.take())
    }

    /// Messages written so far (queued ones not yet).
    pub fn message_count(&self) -> u64 {
        lock(&self.writer).message_count()
    }

    /// Payload bytes written so far.
    pub fn payload_bytes(&self) -> u64 {
        lock(&self.writer).payload_bytes()
    }

    /// Writes everything queued, then finishes the bag (see [`BagWriter::finish`]).
    /// A write error not yet returned by [`ThreadedWriter::write`] is returned after
    /// the bag is finished with what was written.
    pub fn finish(self) -> Result<BagMetadata, BagError> {
        let ThreadedWriter {
            writer,
            queue,
            thread,
        } = self;
        drop(queue);
        let written = join(thread);
        let writer = Arc::try_unwrap(writer)
            .ok()
            .expect("the writer thread has ended: this is the only reference");
        let meta = writer
            .into_inner()
            .unwrap_or_else(|p| p.into_inner())
            .finish();
        written.and(meta)
    }
}

/// Waits for the writer thread to write everything queued; its error if it stopped.
fn join(thread: Option<JoinHandle<Result<(), BagError>>>) -> Result<(), BagError> {
    match thread.map(JoinHandle::join) {
        Some(Ok(result)) => result,
        Some(Err(_)) => Err(BagError::Topic {
            topic: "(all)".into(),
            reason: "the bag writer thread panicked".into(),
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BagReader, WriterOptions};

    fn spec(name: &str) -> TopicSpec {
        TopicSpec {
            name: name.into(),
            type_name: "std_msgs/msg/String".into(),
            offered_qos: vec![],
            schema_text: None,
        }
    }

    #[test]
    fn everything_queued_is_in_the_finished_bag_in_order() {
        let dir = std::env::temp_dir().join(format!("auv_threaded_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut w = ThreadedWriter::new(BagWriter::create(&dir, WriterOptions::default()).unwrap());
        let id = w.add_topic(spec("/chatter")).unwrap();
        // std_msgs/String "k": CDR header, length 2, 'k', NUL.
        for k in 0..500u64 {
            let data = vec![0, 1, 0, 0, 2, 0, 0, 0, b'a' + (k % 26) as u8, 0];
            w.write(id, 1_000 + k, 1_000 + k, data).unwrap();
            if k == 250 {
                w.flush().unwrap();
            }
        }
        let meta = w.finish().unwrap();
        assert_eq!(meta.message_count, 500);
        let mut times = Vec::new();
        BagReader::open(&dir)
            .unwrap()
            .read(|m| {
                times.push(m.log_time_ns);
                std::ops::ControlFlow::Continue(())
            })
            .unwrap();
        assert_eq!(times, (1_000..1_500).collect::<Vec<u64>>());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_write_error_surfaces_on_a_later_write() {
        let dir = std::env::temp_dir().join(format!("auv_threaded_err_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let other = std::env::temp_dir().join(format!("auv_threaded_other_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&other);
        let mut foreign = BagWriter::create(&other, WriterOptions::default()).unwrap();
        foreign.add_topic(spec("/a")).unwrap();
        let bad = foreign.add_topic(spec("/b")).unwrap();
        let mut w = ThreadedWriter::new(BagWriter::create(&dir, WriterOptions::default()).unwrap());
        w.add_topic(spec("/a")).unwrap();
        // An id this writer never gave out: the thread stops on it.
        w.write(bad, 1, 1, vec![0, 1, 0, 0]).unwrap();
        let mut later = Ok(());
        for k in 0..1000 {
            later = w.write(bad, k, k, vec![0, 1, 0, 0]);
            if later.is_err() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        let e = later.unwrap_err().to_string();
        assert!(e.contains("unknown topic id 1"), "{e}");
        // The bag still finishes, with what was written before.
        assert_eq!(w.finish().unwrap().message_count, 0);
        drop(foreign);
        let _ = std::fs::remove_dir_all(&dir);
        let _ = std::fs::remove_dir_all(&other);
    }
}
