//! girona_sim's behaviour without DDS: when the simulator steps (real time scaled,
//! as fast as it can, or in lockstep with a command stamped at the current sim time),
//! with which command (the newest valid one, zero thrust once it is older than the
//! setpoint timeout), and when an episode starts. Time is injected as in the other
//! cores: commands are recorded with `on_command`, [`SimCore::poll`] makes the step
//! that is due and returns what to publish and log, [`SimCore::next_deadline`] says
//! when to poll again. The rules are the simulator table of docs/architecture.md.

use crate::SimError;
use crate::episode::{Event, EventKind};
use crate::navigator::{LatLon, Navigator};
use crate::ros::{self, Frames};
use crate::simulator::{Command, Simulator};
use crate::velocity_controller::{self, VelocityRequest};
use auv_msgs::auv::EpisodeEvent;
use auv_msgs::cola2_msgs::{self, NavSts};
use auv_msgs::geometry_msgs::{TwistStamped, WrenchStamped};
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::rosgraph_msgs::Clock;
use auv_msgs::sensor_msgs::{FluidPressure, Imu};
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::Float64MultiArray;
use auv_msgs::tf2_msgs::TFMessage;
use auv_timing::{Throttle, held_back};
use nalgebra::Vector6;
use std::time::{Duration, Instant};

/// How far behind real time the realtime mode may fall before it starts counting
/// from now again (a stalled host must not make the simulator race to catch up).
const REANCHOR_AFTER: Duration = Duration::from_secs(1);
/// How often a repeated warning is said again (with the count held back).
const WARN_PERIOD: Duration = Duration::from_secs(5);

/// How the simulator's time advances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// One control period per `period / rate_factor` of wall time.
    Realtime { rate_factor: f64 },
    /// One control period per poll.
    Fast,
    /// One control period per command stamped at the current sim time; without one
    /// for `timeout`, the state is published again and the wait goes on.
    Lockstep { timeout: Duration },
}

/// Which vehicle software the simulator stands in for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Interface {
    /// Our own topics: dvl/twist, imu/data, pressure; thrusters/setpoints in.
    Native,
    /// COLA2's as well: `navigator/navigation` (NavSts) from a navigator whose NED
    /// origin is here; `controller/thruster_setpoints` in.
    Cola2 { origin: LatLon },
}

/// The node's parameters that decide behaviour.
#[derive(Debug, Clone)]
pub struct Settings {
    pub mode: Mode,
    pub interface: Interface,
    /// Episode k is seeded `seed + k`.
    pub seed: u64,
    /// Realtime and fast: a command older than this (sim time) means zero thrust, ns.
    pub setpoint_timeout_ns: u64,
    /// Start a new episode when one ends.
    pub auto_reset: bool,
    /// Stop after this many episodes ended; 0: never.
    pub max_episodes: u64,
    /// The command topic, as warnings name it.
    pub command_topic: String,
}

/// A command as received: its stamp (ns), if it had one, and what to apply.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    pub stamp_ns: Option<u64>,
    what: Requested,
}

#[derive(Debug, Clone, PartialEq)]
enum Requested {
    Setpoints(Vec<f64>),
    Wrench(Vector6<f64>),
    /// COLA2's controller/body_velocity_req, flown by [`velocity_controller`].
    Velocity(VelocityRequest),
}

impl Received {
    /// thrusters/setpoints, stamped by its label in lockstep runs.
    pub fn setpoints(msg: &Float64MultiArray) -> Received {
        let s = Setpoints::from_msg(msg);
        Received {
            stamp_ns: s.stamp.map(|t| t.to_nanos().max(0) as u64),
            what: Requested::Setpoints(s.values),
        }
    }

    /// COLA2's controller/thruster_setpoints, stamped by its header: every stamp is
    /// a stamp (a lockstep run's first command answers the state at 0 s).
    pub fn cola2_setpoints(msg: &cola2_msgs::Setpoints) -> Received {
        Received {
            stamp_ns: Some(msg.header.stamp.to_nanos().max(0) as u64),
            what: Requested::Setpoints(msg.setpoints.clone()),
        }
    }

    /// COLA2's controller/body_velocity_req, stamped by its header as the setpoints.
    pub fn cola2_velocity(msg: &cola2_msgs::BodyVelocityReq) -> Received {
        Received {
            stamp_ns: Some(msg.header.stamp.to_nanos().max(0) as u64),
            what: Requested::Velocity(VelocityRequest::from_msg(msg)),
        }
    }

    /// thrusters/wrench (body force and torque), stamped by its header (0: unstamped).
    pub fn wrench(msg: &WrenchStamped) -> Received {
        let ns = msg.header.stamp.to_nanos();
        Received {
            stamp_ns: (ns > 0).then_some(ns as u64),
            what: Requested::Wrench(ros::wrench_frd(msg)),
        }
    }

    /// Why `sim` cannot fly it, if it cannot.
    fn refused(&self, sim: &Simulator) -> Option<String> {
        match &self.what {
            Requested::Setpoints(s) => sim.validate(Command::Setpoints(s)).err(),
            Requested::Wrench(w) => sim.validate(Command::Wrench(*w)).err(),
            Requested::Velocity(r) => return r.invalid(),
        }
        .map(|e| e.to_string())
    }

    /// The step under it: a velocity request through the controller, from the
    /// vehicle's velocity now.
    fn step(&self, sim: &mut Simulator) -> Result<Vec<Event>, SimError> {
        match &self.what {
            Requested::Setpoints(s) => sim.step(Command::Setpoints(s)),
            Requested::Wrench(w) => sim.step(Command::Wrench(*w)),
            Requested::Velocity(r) => {
                let velocity = sim.state().velocity;
                let wrench = velocity_controller::wrench(sim.vehicle(), r, &velocity);
                let setpoints = velocity_controller::setpoints(sim.thrusters(), r, &wrench);
                sim.step(Command::Setpoints(&setpoints))
            }
        }
    }
}

/// One state of the vehicle as girona_sim publishes it.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub clock: Clock,
    pub odometry: Odometry,
    pub dvl: TwistStamped,
    pub imu: Imu,
    /// On the steps the pressure sensor reads.
    pub pressure: Option<FluidPressure>,
    pub tf: TFMessage,
    /// The COLA2 interface's navigator/navigation.
    pub nav_sts: Option<NavSts>,
}

/// What the node does after a poll, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// /clock, ground truth, DVL, IMU, pressure (when due), /tf and (COLA2) the
    /// navigation of the current state.
    State(Box<State>),
    /// On episode/events; always before the state it is stamped with.
    Event(EpisodeEvent),
    Log(log::Level, String),
    /// max_episodes episodes have ended: the node stops.
    Stop,
}

/// girona_sim as a state machine.
pub struct SimCore {
    sim: Simulator,
    frames: Frames,
    settings: Settings,
    /// The newest valid command and the sim time it arrived at, ns.
    last: Option<(Received, u64)>,
    /// Lockstep: the valid command stamped at the current sim time, once it came.
    ready: Option<Received>,
    /// Whether the last step ran on zero thrust for want of a fresh command.
    stale: bool,
    episodes_ended: u64,
    /// A new episode starts at the next control step (after an episode ended with
    /// auto_reset, or on ~/reset), so every stamp has exactly one state.
    reset_pending: bool,
    /// Realtime: the wall instant and sim time the schedule counts from.
    anchor: (Instant, u64),
    /// Lockstep: when the wait for the current step's command times out.
    wait_until: Instant,
    stopped: bool,
    /// COLA2's controller/disable_thrusters was called (and enable_thrusters not
    /// since): zero thrust whatever comes.
    thrusters_disabled: bool,
    navigator: Option<Navigator>,
    bad_input: Throttle,
    out: Vec<Output>,
}

impl SimCore {
    /// The node started at `now` with `sim` just made (its first episode's RESET is
    /// `reset`): the RESET and the first state are published at the first poll.
    pub fn new(
        sim: Simulator,
        reset: &Event,
        frames: Frames,
        settings: Settings,
        now: Instant,
    ) -> SimCore {
        let navigator = match settings.interface {
            Interface::Native => None,
            Interface::Cola2 { origin } => Some(Navigator::new(origin)),
        };
        let mut core = SimCore {
            anchor: (now, sim.time_ns()),
            wait_until: now + lockstep_timeout(&settings),
            sim,
            frames,
            settings,
            last: None,
            ready: None,
            stale: true,
            episodes_ended: 0,
            reset_pending: false,
            stopped: false,
            thrusters_disabled: false,
            navigator,
            bad_input: Throttle::new(WARN_PERIOD),
            out: Vec::new(),
        };
        core.event(reset);
        core.state();
        core
    }

    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// A command arrived. Realtime and fast: the newest valid one is used from the
    /// next step on. Lockstep: only one stamped at the current sim time steps it.
    /// An invalid one (NaN, wrong length) is refused and the last safe one stays.
    pub fn on_command(&mut self, r: Received) {
        let now = self.sim.time_ns();
        if let Mode::Lockstep { .. } = self.settings.mode {
            match r.stamp_ns {
                Some(t) if t == now => {}
                Some(t) if t < now => {
                    let line = format!("lockstep: dropping a command for t = {t} ns (now {now})");
                    return self.log(log::Level::Debug, line);
                }
                Some(t) => {
                    let line = format!(
                        "lockstep: command stamped {:.3} s is ahead of sim time {:.3} s; ignored",
                        t as f64 * 1e-9,
                        now as f64 * 1e-9
                    );
                    return self.log(log::Level::Warn, line);
                }
                None => {
                    let line = format!(
                        "lockstep: unstamped command on {} ignored (label thrusters@<sec>.<nanosec> \
                         or a header stamp is needed)",
                        self.settings.command_topic
                    );
                    return self.log(log::Level::Warn, line);
                }
            }
        }
        match r.refused(&self.sim) {
            None => {
                if let Mode::Lockstep { .. } = self.settings.mode {
                    self.ready = Some(r.clone());
                }
                self.last = Some((r, now));
            }
            Some(e) => {
                let line = format!(
                    "{}: {e}; keeping the last safe command",
                    self.settings.command_topic
                );
                self.log(log::Level::Warn, line);
            }
        }
    }

    /// A command that could not be decoded: warned about (rate limited), skipped; the
    /// last safe command stays.
    pub fn on_bad_input(&mut self, error: &dyn std::fmt::Display, now: Instant) {
        if let Some(n) = self.bad_input.hit_at(now) {
            let line = format!("{error}; message skipped{}", held_back(n));
            self.log(log::Level::Warn, line);
        }
    }

    /// `~/reset` was called: the next control step starts a new episode. Returns the
    /// service's answer.
    pub fn on_reset_request(&mut self) -> String {
        self.reset_pending = true;
        format!(
            "episode {} (seed {}) starts at the next control step",
            self.sim.episode().id + 1,
            self.next_seed()
        )
    }

    /// COLA2's controller/enable_thrusters (`enable`) or disable_thrusters was called;
    /// returns the service's answer. Disabled thrusters get zero thrust, commands or
    /// not, until enabled again.
    pub fn on_thrusters_enabled(&mut self, enable: bool) -> String {
        let line = match (enable, self.thrusters_disabled) {
            (true, true) => "thrusters enabled",
            (true, false) => "thrusters were already enabled",
            (false, false) => "thrusters disabled: zero thrust until enable_thrusters",
            (false, true) => "thrusters were already disabled",
        };
        self.thrusters_disabled = !enable;
        self.log(log::Level::Info, line.to_owned());
        line.to_owned()
    }

    /// Lockstep: whether the step waits for its command.
    pub fn awaits_command(&self) -> bool {
        matches!(self.settings.mode, Mode::Lockstep { .. }) && self.ready.is_none()
    }

    /// When to poll next: the next real-time step, the lockstep wait's timeout, or
    /// (fast, or a lockstep command in) at once.
    pub fn next_deadline(&self, now: Instant) -> Instant {
        match self.settings.mode {
            Mode::Realtime { rate_factor } => self.realtime_due(rate_factor),
            Mode::Fast => now,
            Mode::Lockstep { .. } if self.ready.is_some() => now,
            Mode::Lockstep { .. } => self.wait_until,
        }
    }

    /// Makes the step due at `now`, if one is; returns what to publish and log.
    pub fn poll(&mut self, now: Instant) -> Result<Vec<Output>, SimError> {
        if self.stopped {
            return Ok(std::mem::take(&mut self.out));
        }
        let command = match self.settings.mode {
            Mode::Realtime { rate_factor } => {
                let due = self.realtime_due(rate_factor);
                if now > due + REANCHOR_AFTER {
                    let line = format!(
                        "{:.1} s behind real time x{rate_factor}: re-anchoring",
                        (now - due).as_secs_f64()
                    );
                    self.log(log::Level::Warn, line);
                    self.anchor = (now, self.sim.time_ns());
                } else if now < due {
                    return Ok(std::mem::take(&mut self.out));
                }
                self.fresh_command()
            }
            Mode::Fast => self.fresh_command(),
            Mode::Lockstep { timeout } => match self.ready.take() {
                Some(r) => {
                    self.wait_until = now + timeout;
                    Some(r)
                }
                None => {
                    if now >= self.wait_until {
                        let line = format!(
                            "lockstep: no command stamped {:.3} s on {} within {:.1} s; \
                             re-publishing the state and waiting",
                            self.sim.time_ns() as f64 * 1e-9,
                            self.settings.command_topic,
                            timeout.as_secs_f64()
                        );
                        self.log(log::Level::Warn, line);
                        self.state();
                        self.wait_until = now + timeout;
                    }
                    return Ok(std::mem::take(&mut self.out));
                }
            },
        };
        self.step(command)?;
        Ok(std::mem::take(&mut self.out))
    }

    /// One control period with `command` (zero thrust without one), or the reset
    /// step; events before the state they are stamped with.
    fn step(&mut self, command: Option<Received>) -> Result<(), SimError> {
        let zero = vec![0.0; self.sim.thrusters().len()];
        if self.reset_pending {
            // The reset spends one control period: time advances, then the new
            // episode's RESET (sensor nodes switch worlds on it) and first state.
            let seed = self.next_seed();
            self.sim.step(Command::Setpoints(&zero))?;
            let event = self.sim.reset(seed)?;
            self.reset_pending = false;
            self.last = None;
            self.event(&event);
            self.state();
            return Ok(());
        }
        let events = match &command {
            Some(c) if !self.thrusters_disabled => c.step(&mut self.sim)?,
            _ => self.sim.step(Command::Setpoints(&zero))?,
        };
        for e in &events {
            self.event(e);
        }
        self.state();
        if events.iter().any(|e| e.kind != EventKind::WaypointReached) {
            self.episodes_ended += 1;
            let max = self.settings.max_episodes;
            if max > 0 && self.episodes_ended >= max {
                self.log(
                    log::Level::Info,
                    format!("{max} episode(s) ended: stopping"),
                );
                self.out.push(Output::Stop);
                self.stopped = true;
            }
            self.reset_pending = self.settings.auto_reset;
        }
        Ok(())
    }

    /// Realtime and fast: the newest command, or none (zero thrust) once it is older
    /// than the timeout; says when commands stop and when they return.
    fn fresh_command(&mut self) -> Option<Received> {
        let now = self.sim.time_ns();
        let timeout_ns = self.settings.setpoint_timeout_ns;
        let fresh = self
            .last
            .as_ref()
            .is_some_and(|(_, at)| now.saturating_sub(*at) <= timeout_ns);
        let topic = &self.settings.command_topic;
        if fresh && self.stale {
            let line = format!("commands on {topic} arriving: thrusters enabled");
            self.log(log::Level::Info, line);
        } else if !fresh && !self.stale && self.last.is_some() {
            let line = format!(
                "no command on {topic} for more than {} s: zero thrust until they return",
                timeout_ns as f64 * 1e-9
            );
            self.log(log::Level::Warn, line);
        }
        self.stale = !fresh;
        self.last.as_ref().filter(|_| fresh).map(|(r, _)| r.clone())
    }

    /// The wall instant the next control period is due in real time.
    fn realtime_due(&self, rate_factor: f64) -> Instant {
        let period = self.sim.scenario().control_period_ns;
        let ahead_ns = self.sim.time_ns() + period - self.anchor.1;
        self.anchor.0 + Duration::from_secs_f64(ahead_ns as f64 * 1e-9 / rate_factor)
    }

    /// The seed of the next episode: `seed` + its index.
    fn next_seed(&self) -> u64 {
        let next_id = self.sim.episode().id.wrapping_add(1);
        crate::world::episode_seed(self.settings.seed, next_id)
    }

    fn event(&mut self, e: &Event) {
        let line = format!(
            "episode {} at {:.1} s: {:?} (waypoint {})",
            e.episode_id,
            e.time_ns as f64 * 1e-9,
            e.kind,
            e.waypoint_index
        );
        self.log(log::Level::Info, line);
        self.out.push(Output::Event(ros::event(e, &self.frames)));
    }

    fn state(&mut self) {
        let (sim, frames) = (&self.sim, &self.frames);
        let nav_sts = (self.navigator.as_mut()).map(|n| ros::nav_sts(&n.update(sim), frames));
        self.out.push(Output::State(Box::new(State {
            clock: ros::clock(sim),
            odometry: ros::odometry(sim, frames),
            dvl: ros::dvl(sim, frames),
            imu: ros::imu(sim, frames),
            pressure: ros::pressure(sim, frames),
            tf: ros::tf(sim, frames),
            nav_sts,
        })));
    }

    fn log(&mut self, level: log::Level, line: String) {
        self.out.push(Output::Log(level, line));
    }
}

fn lockstep_timeout(settings: &Settings) -> Duration {
    match settings.mode {
        Mode::Lockstep { timeout } => timeout,
        _ => Duration::ZERO,
    }
}
