//! A ROS 2 node as every binary of ours starts one: arguments, environment,
//! parameters, context, background spinner, sim clock, logging and stop handling in
//! one place, with typed publishers and subscribers of [`auv_msgs::RosMessage`] types.

use crate::args::RosArgs;
use crate::clock::NodeClock;
use crate::discovery::{RosEnv, create_context};
use crate::names::{normalize_namespace, resolve, validate_node_name};
use crate::params::{ParamSpec, Params};
use crate::recv_delay::{DelaySpec, HoldQueue};
use crate::shutdown::Shutdown;
use crate::{RuntimeError, logging, qos};
use auv_msgs::RosMessage;
use auv_msgs::rosgraph_msgs::Clock;
use futures::StreamExt;
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions, ParameterValue, QosProfile};
use std::sync::Mutex;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What a binary declares about itself; everything else comes from the command line
/// and environment.
pub struct NodeConfig {
    /// Node name unless `-r __node:=` says otherwise.
    pub name: &'static str,
    /// Namespace unless `-r __ns:=` says otherwise (e.g. `/girona500`).
    pub namespace: &'static str,
    /// Declared parameters; `use_sim_time` is added for every node.
    pub params: Vec<ParamSpec>,
}

/// A running node. Dropping it stops the spinner; call [`RosNode::shutdown`] to also
/// linger so that reliable messages still queued reach their readers.
pub struct RosNode {
    /// The node's DDS participant, for graph queries.
    context: ros2_client::Context,
    node: ros2_client::Node,
    namespace: String,
    name: String,
    args: RosArgs,
    specs: Vec<ParamSpec>,
    clock: NodeClock,
    shutdown: Shutdown,
    /// The test hook's delay of received messages ([`crate::recv_delay`]).
    recv_delay: Option<DelaySpec>,
    /// Declared after `node`: dropping the node signals the spinner to stop, then
    /// this joins it.
    _spinner: SpinnerThread,
}

struct SpinnerThread(Option<JoinHandle<()>>);

impl Drop for SpinnerThread {
    fn drop(&mut self) {
        if let Some(handle) = self.0.take() {
            let _ = handle.join();
        }
    }
}

impl Drop for RosNode {
    fn drop(&mut self) {
        // RustDDS reports entities removed after its event loop ended as errors; at
        // teardown that is expected, not news.
        logging::quiet_middleware();
    }
}

impl RosNode {
    /// Starts a node from the process's arguments and environment.
    pub fn from_env(config: NodeConfig) -> Result<RosNode, RuntimeError> {
        let args = RosArgs::parse(std::env::args().skip(1))?;
        let env = RosEnv::from_env()?;
        let shutdown = Shutdown::on_signals().map_err(RuntimeError::Signals)?;
        Self::start(config, args, env, shutdown)
    }

    /// Starts a node from explicit arguments, environment and stop flag (tests).
    pub fn start(
        config: NodeConfig,
        args: RosArgs,
        env: RosEnv,
        shutdown: Shutdown,
    ) -> Result<RosNode, RuntimeError> {
        logging::init(
            args.log_level.unwrap_or(log::LevelFilter::Info),
            args.stdout_logs,
        );
        let name = args
            .special("__node", config.name)
            .or(args.special("__name", config.name));
        let name = name.unwrap_or(config.name).to_owned();
        validate_node_name(&name)?;
        let namespace =
            normalize_namespace(args.special("__ns", &name).unwrap_or(config.namespace))?;
        let fq_name = if namespace == "/" {
            format!("/{name}")
        } else {
            format!("{namespace}/{name}")
        };

        let mut specs = config.params;
        if !specs.iter().any(|s| s.name == "use_sim_time") {
            specs.push(ParamSpec::bool(
                "use_sim_time",
                false,
                "follow /clock (rosgraph_msgs/Clock)",
            ));
        }
        let params = Params::resolve(&specs, &args, &fq_name)?;
        for ignored in &params.ignored {
            log::warn!(
                "parameter `{ignored}` from a wildcard section is not one of {fq_name}'s; ignored"
            );
        }
        let use_sim_time =
            params.values.get("use_sim_time") == Some(&ParameterValue::Boolean(true));
        let recv_delay = DelaySpec::from_env().map_err(crate::EnvError::RecvDelay)?;
        if let Some(d) = &recv_delay {
            log::warn!(
                "test hook {}: holding back received messages {:?}..={:?} ({})",
                crate::recv_delay::ENV,
                d.min,
                d.max,
                match d.topics.is_empty() {
                    true => "every topic".to_owned(),
                    false => d.topics.join(", "),
                }
            );
        }

        let mut options = NodeOptions::new()
            .enable_rosout(args.rosout_logs)
            .allow_undeclared_parameters(false)
            .parameter_validator(Box::new(validator(specs.clone())));
        for (name, value) in &params.values {
            options = options.declare_parameter(name, value.clone());
        }
        let context = create_context(env)?;
        let ros_name = NodeName::new(&namespace, &name)
            .map_err(|e| RuntimeError::Middleware(format!("node name {fq_name}: {e}")))?;
        let mut node = context
            .new_node(ros_name, options)
            .map_err(|e| RuntimeError::Middleware(format!("cannot create node {fq_name}: {e}")))?;

        let clock = NodeClock::new(use_sim_time);
        let logger_name = fq_name.trim_start_matches('/').replace('/', ".");
        logging::attach_rosout(node.logging_handle(), clock.clone(), logger_name);

        let spinner = node.spinner().map_err(RuntimeError::from)?;
        let clock_sub = match use_sim_time {
            true => Some(Self::subscribe_raw::<Clock>(
                &mut node,
                "/clock",
                qos::reliable(10),
            )?),
            false => None,
        };
        let clock_writer = clock.clone();
        let spinner = std::thread::Builder::new()
            .name("ros-spinner".into())
            .spawn(move || {
                let clock_task = async move {
                    let Some(sub) = clock_sub else {
                        return std::future::pending().await;
                    };
                    let mut stream = std::pin::pin!(sub.async_stream());
                    while let Some(sample) = stream.next().await {
                        match sample {
                            Ok((clock, _)) => clock_writer.set_sim_time(clock.clock),
                            Err(e) => log::warn!("bad /clock sample: {e}"),
                        }
                    }
                };
                let spin = async {
                    if let Err(e) = spinner.spin().await {
                        log::error!("ROS spinner stopped: {e}");
                    }
                };
                smol::block_on(futures::future::select(
                    std::pin::pin!(spin),
                    std::pin::pin!(clock_task),
                ));
            })
            .map_err(RuntimeError::Signals)?;

        log::info!(
            "node {fq_name} started (domain {}, {:?}, sim time {use_sim_time})",
            env.domain_id,
            env.range
        );
        Ok(RosNode {
            context,
            node,
            namespace,
            name,
            args,
            specs,
            clock,
            shutdown,
            recv_delay,
            _spinner: SpinnerThread(Some(spinner)),
        })
    }

    fn subscribe_raw<M: RosMessage>(
        node: &mut ros2_client::Node,
        full_name: &str,
        qos: QosProfile,
    ) -> Result<ros2_client::Subscription<M>, RuntimeError> {
        let topic = Self::topic::<M>(node, full_name, &qos)?;
        Ok(node.create_subscription::<M>(&topic, Some(qos))?)
    }

    fn topic<M: RosMessage>(
        node: &mut ros2_client::Node,
        full_name: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, RuntimeError> {
        let ros_name = Name::parse(full_name)
            .map_err(|e| RuntimeError::Middleware(format!("topic {full_name}: {e}")))?;
        let t = M::type_name();
        let type_name = MessageTypeName::new(t.package, t.name);
        Ok(node.create_topic(&ros_name, type_name, qos)?)
    }

    /// The ros2-client node, for the service module (servers, clients, matching).
    pub(crate) fn ros_node(&self) -> &ros2_client::Node {
        &self.node
    }

    pub(crate) fn ros_node_mut(&mut self) -> &mut ros2_client::Node {
        &mut self.node
    }

    /// The absolute name `name` resolves to in this node, after remapping.
    pub fn resolve_topic(&self, name: &str) -> Result<String, RuntimeError> {
        Ok(resolve(
            name,
            &self.namespace,
            &self.name,
            &self.args.remaps,
        )?)
    }

    /// A publisher on `name` (relative names are in the node's namespace).
    pub fn publisher<M: RosMessage>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<Publisher<M>, RuntimeError> {
        let topic_name = self.resolve_topic(name)?;
        let topic = Self::topic::<M>(&mut self.node, &topic_name, &qos)?;
        let inner = self.node.create_publisher::<M>(&topic, Some(qos))?;
        Ok(Publisher {
            inner,
            topic: topic_name,
        })
    }

    /// A subscription on `name` (relative names are in the node's namespace).
    pub fn subscriber<M: RosMessage>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<Subscriber<M>, RuntimeError> {
        let topic_name = self.resolve_topic(name)?;
        let inner = Self::subscribe_raw::<M>(&mut self.node, &topic_name, qos)?;
        let held = self
            .recv_delay
            .as_ref()
            .filter(|d| d.applies_to(&topic_name))
            .map(|d| Mutex::new(HoldQueue::new(d.clone(), &topic_name)));
        Ok(Subscriber {
            inner,
            topic: topic_name,
            held,
        })
    }

    /// Current value of a declared parameter (it may have been set at run time).
    pub fn param(&self, name: &str) -> Result<ParameterValue, RuntimeError> {
        let declared = self.specs.iter().any(|s| s.name == name);
        declared
            .then(|| self.node.get_parameter(name))
            .flatten()
            .ok_or_else(|| crate::ParamError::Undeclared(name.to_owned()).into())
    }

    pub fn param_f64(&self, name: &str) -> Result<f64, RuntimeError> {
        match self.param(name)? {
            ParameterValue::Double(d) => Ok(d),
            ParameterValue::Integer(i) => Ok(i as f64),
            other => Err(type_error(name, "a double", other)),
        }
    }

    pub fn param_i64(&self, name: &str) -> Result<i64, RuntimeError> {
        match self.param(name)? {
            ParameterValue::Integer(i) => Ok(i),
            other => Err(type_error(name, "an integer", other)),
        }
    }

    pub fn param_bool(&self, name: &str) -> Result<bool, RuntimeError> {
        match self.param(name)? {
            ParameterValue::Boolean(b) => Ok(b),
            other => Err(type_error(name, "a bool", other)),
        }
    }

    pub fn param_string(&self, name: &str) -> Result<String, RuntimeError> {
        match self.param(name)? {
            ParameterValue::String(s) => Ok(s),
            other => Err(type_error(name, "a string", other)),
        }
    }

    pub fn param_f64_array(&self, name: &str) -> Result<Vec<f64>, RuntimeError> {
        match self.param(name)? {
            ParameterValue::DoubleArray(v) => Ok(v),
            ParameterValue::IntegerArray(v) => Ok(v.into_iter().map(|i| i as f64).collect()),
            other => Err(type_error(name, "a double array", other)),
        }
    }

    /// Arguments that were not ROS arguments, for the binary's own flags.
    /// The node's DDS participant (cheap to clone): what it has discovered of the
    /// graph, e.g. `discovered_topics_raw()`, without a second participant.
    pub fn context(&self) -> &ros2_client::Context {
        &self.context
    }

    pub fn user_args(&self) -> &[String] {
        &self.args.user
    }

    pub fn clock(&self) -> &NodeClock {
        &self.clock
    }

    pub fn stop(&self) -> &Shutdown {
        &self.shutdown
    }

    /// `/ns/name`.
    pub fn fully_qualified_name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// Runs `work` until it ends or a stop is requested, whichever is first.
    pub fn run_until_stopped<T>(&self, work: impl Future<Output = T>) -> Option<T> {
        self.shutdown.run_until(work)
    }

    /// Stops the node after `linger`, during which reliable messages already queued
    /// are still sent and repaired (publishing returns once queued, not delivered).
    pub fn shutdown(self, linger: Duration) {
        std::thread::sleep(linger);
        log::info!("node {} stopped", self.fully_qualified_name());
    }
}

fn type_error(name: &str, expected: &'static str, found: ParameterValue) -> RuntimeError {
    RuntimeError::Param(crate::ParamError::WrongType {
        name: name.to_owned(),
        origin: "the node's parameter store".into(),
        expected,
        found: format!("{found:?}"),
    })
}

/// Checks parameter sets from outside (`ros2 param set`, rclpy) against the specs:
/// the exact declared type, finite and within range. (ros2-client handles
/// `use_sim_time` itself, without calling this; our clock keeps its start-up source.)
fn validator(
    specs: Vec<ParamSpec>,
) -> impl Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync {
    move |name, value| {
        let spec = specs
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| format!("unknown parameter `{name}`"))?;
        let checked = spec
            .check(value.clone(), "set_parameters")
            .map_err(|e| e.to_string())?;
        if &checked != value {
            return Err(format!(
                "parameter `{name}` must be {} like its default ({})",
                spec.type_name(),
                crate::params::plain(&spec.default)
            ));
        }
        log::info!("parameter `{name}` set to {}", crate::params::plain(value));
        Ok(())
    }
}

/// How long [`Publisher::wait_delivered`] callers wait: longer than a reliable
/// writer's slowest heartbeat period (1 s), after which a subscriber that lost a
/// message asks for it again.
pub const DELIVERY_WAIT: Duration = Duration::from_millis(1500);

/// Typed publisher bound to its resolved topic name.
pub struct Publisher<M: RosMessage> {
    inner: ros2_client::Publisher<M>,
    topic: String,
}

impl<M: RosMessage> Publisher<M> {
    /// Queues `message` for sending. Reliable topics with a full window wait up to
    /// 100 ms, then fail naming the topic.
    pub fn publish(&self, message: M) -> Result<(), RuntimeError> {
        self.inner
            .publish(message)
            .map_err(|e| RuntimeError::Publish {
                topic: self.topic.clone(),
                reason: e.to_string(),
            })
    }

    /// Waits up to `max_wait` ([`DELIVERY_WAIT`] lets a lost message be repaired) until
    /// every matched reliable subscription has acknowledged all that was published
    /// here; false when the wait ran out. An acknowledged message is in the
    /// subscriber's queue, so a message published after it on another topic cannot
    /// reach that subscriber first (DDS orders delivery per writer only).
    pub fn wait_delivered(&self, max_wait: Duration) -> Result<bool, RuntimeError> {
        self.inner
            .wait_for_acknowledgments(max_wait)
            .map_err(|e| RuntimeError::Publish {
                topic: self.topic.clone(),
                reason: format!("waiting for acknowledgements: {e}"),
            })
    }

    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// Number of matched subscriptions right now.
    pub fn subscription_count(&self, node: &RosNode) -> usize {
        self.inner.get_subscription_count(&node.node)
    }
}

/// Where a received message came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleInfo {
    /// The publishing writer's GID.
    pub writer: [u8; 16],
    /// The writer's sequence number of this message (1 for its first).
    pub sequence: i64,
    /// When the writer sent it, ns since the Unix epoch (wall clock).
    pub source_timestamp_ns: Option<i64>,
}

impl From<&ros2_client::MessageInfo> for SampleInfo {
    fn from(info: &ros2_client::MessageInfo) -> SampleInfo {
        SampleInfo {
            writer: info.publisher_gid().to_bytes16(),
            sequence: info.sequence_number(),
            source_timestamp_ns: info.source_timestamp().map(|t| t.to_nanos()),
        }
    }
}

/// Typed subscription bound to its resolved topic name.
pub struct Subscriber<M: RosMessage> {
    inner: ros2_client::Subscription<M>,
    topic: String,
    /// Messages the test hook holds back ([`crate::recv_delay`]); `None` normally.
    held: Option<Mutex<HoldQueue<(M, SampleInfo)>>>,
}

impl<M: RosMessage> Subscriber<M> {
    /// The next message; a payload that does not decode is an error naming the topic
    /// (the subscription stays usable).
    pub async fn recv(&self) -> Result<M, RuntimeError> {
        self.recv_with_info().await.map(|(m, _)| m)
    }

    /// The next message with where it came from: the writer and its sequence number
    /// (for counting what was lost, see [`crate::SequenceGaps`]) and the writer's
    /// source timestamp.
    pub async fn recv_with_info(&self) -> Result<(M, SampleInfo), RuntimeError> {
        let Some(held) = &self.held else {
            return self.take_next().await;
        };
        loop {
            if let Some(sample) = self.release(held)? {
                return Ok(sample);
            }
            let next = held.lock().expect("hold queue").next_release();
            let arrival = std::pin::pin!(self.take_next());
            let timer = match next {
                Some(at) => smol::Timer::at(at),
                None => smol::Timer::never(),
            };
            if let futures::future::Either::Left((sample, _)) =
                futures::future::select(arrival, timer).await
            {
                held.lock()
                    .expect("hold queue")
                    .hold(sample?, Instant::now());
            }
        }
    }

    /// The next message if one is waiting.
    pub fn try_recv(&self) -> Result<Option<M>, RuntimeError> {
        match &self.held {
            None => self.take_now().map(|o| o.map(|(m, _)| m)),
            Some(held) => self.release(held).map(|o| o.map(|(m, _)| m)),
        }
    }

    async fn take_next(&self) -> Result<(M, SampleInfo), RuntimeError> {
        self.inner
            .async_take()
            .await
            .map(|(m, info)| (m, SampleInfo::from(&info)))
            .map_err(|e| self.read_error(e))
    }

    fn take_now(&self) -> Result<Option<(M, SampleInfo)>, RuntimeError> {
        self.inner
            .take()
            .map(|o| o.map(|(m, info)| (m, SampleInfo::from(&info))))
            .map_err(|e| self.read_error(e))
    }

    /// Holds everything waiting, then hands out what is due.
    fn release(
        &self,
        held: &Mutex<HoldQueue<(M, SampleInfo)>>,
    ) -> Result<Option<(M, SampleInfo)>, RuntimeError> {
        let mut queue = held.lock().expect("hold queue");
        while let Some(sample) = self.take_now()? {
            queue.hold(sample, Instant::now());
        }
        Ok(queue.release(Instant::now()))
    }

    /// The next message, or `None` after `timeout` of silence.
    pub async fn recv_timeout(&self, timeout: Duration) -> Result<Option<M>, RuntimeError> {
        let recv = std::pin::pin!(self.recv());
        let timer = smol::Timer::after(timeout);
        match futures::future::select(recv, timer).await {
            futures::future::Either::Left((result, _)) => result.map(Some),
            futures::future::Either::Right(_) => Ok(None),
        }
    }

    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// Number of matched publishers right now.
    pub fn publisher_count(&self, node: &RosNode) -> usize {
        self.inner.get_publisher_count(&node.node)
    }

    fn read_error(&self, e: ros2_client::ReadError) -> RuntimeError {
        RuntimeError::Receive {
            topic: self.topic.clone(),
            type_name: M::TYPE_NAME,
            reason: e.to_string(),
        }
    }
}
