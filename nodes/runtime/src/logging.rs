//! Logging through the `log` facade, to stderr in rclpy's format and to /rosout
//! (rcl_interfaces/Log), so `ros2 topic echo /rosout` and rqt see our nodes' logs.

use crate::clock::{NodeClock, wall_nanos};
use auv_msgs::builtin_interfaces::Time;
use ros2_client::ros2::LogLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};
use std::cell::Cell;
use std::io::Write;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

/// Crates whose logs are middleware internals: stderr at error and above only (their
/// warnings, e.g. one per UDP fragment of every image, show with `--log-level debug`).
const MIDDLEWARE: [&str; 6] = [
    "rustdds",
    "ros2_client",
    "mio",
    "polling",
    "async_io",
    "speedy",
];

struct Rosout {
    handle: NodeLoggingHandle,
    clock: NodeClock,
    logger_name: String,
}

struct Logger {
    level: log::LevelFilter,
    stderr: bool,
    rosout: OnceLock<Rosout>,
}

static LOGGER: OnceLock<Logger> = OnceLock::new();

/// Set once the node is torn down: middleware logs are no longer shown.
static QUIET_MIDDLEWARE: AtomicBool = AtomicBool::new(false);

thread_local! {
    /// Set while publishing to /rosout, so logs from inside that publish don't recurse.
    static IN_ROSOUT: Cell<bool> = const { Cell::new(false) };
}

fn is_middleware(target: &str) -> bool {
    MIDDLEWARE.iter().any(|m| target.starts_with(m))
}

impl log::Log for Logger {
    fn enabled(&self, meta: &log::Metadata) -> bool {
        let limit = match is_middleware(meta.target()) {
            true if QUIET_MIDDLEWARE.load(Ordering::Relaxed) => log::LevelFilter::Off,
            true if self.level >= log::LevelFilter::Debug => log::LevelFilter::Warn,
            true => log::LevelFilter::Error,
            false => self.level,
        };
        meta.level() <= limit
    }

    fn log(&self, record: &log::Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let rosout = self.rosout.get();
        let stamp = rosout.map_or_else(|| Time::from_nanos(wall_nanos()), |r| r.clock.now());
        let name = rosout.map_or("", |r| r.logger_name.as_str());
        if self.stderr {
            let level = record.level().to_string();
            let _ = writeln!(
                std::io::stderr().lock(),
                "[{level}] [{}.{:09}] [{name}]: {}",
                stamp.sec,
                stamp.nanosec,
                record.args()
            );
        }
        let Some(rosout) = rosout.filter(|_| !is_middleware(record.target())) else {
            return;
        };
        if IN_ROSOUT.with(|f| f.replace(true)) {
            return;
        }
        let level = match record.level() {
            log::Level::Error => LogLevel::Error,
            log::Level::Warn => LogLevel::Warn,
            log::Level::Info => LogLevel::Info,
            log::Level::Debug | log::Level::Trace => LogLevel::Debug,
        };
        rosout.handle.rosout_raw(
            ros2_client::builtin_interfaces::Time::new(stamp.sec, stamp.nanosec),
            level,
            &rosout.logger_name,
            &record.args().to_string(),
            record.file().unwrap_or(""),
            record.module_path().unwrap_or(""),
            record.line().unwrap_or(0),
        );
        IN_ROSOUT.with(|f| f.set(false));
    }

    fn flush(&self) {}
}

/// Installs the process logger (first call wins; a process runs one node).
pub fn init(level: log::LevelFilter, stderr: bool) {
    let logger = LOGGER.get_or_init(|| Logger {
        level,
        stderr,
        rosout: OnceLock::new(),
    });
    if log::set_logger(logger).is_ok() {
        log::set_max_level(level.max(log::LevelFilter::Warn));
    }
}

/// From now on, also publish to /rosout as `logger_name` (`ns.node`, as rcl names
/// node loggers), stamped with the node's clock.
pub fn attach_rosout(handle: NodeLoggingHandle, clock: NodeClock, logger_name: String) {
    if let Some(logger) = LOGGER.get() {
        let _ = logger.rosout.set(Rosout {
            handle,
            clock,
            logger_name,
        });
    }
}

/// Stops showing middleware logs (called once the node's entities are torn down).
pub fn quiet_middleware() {
    QUIET_MIDDLEWARE.store(true, Ordering::Relaxed);
}
