//! Test node for middleware interop: publishes the deterministic payloads of
//! `auv_tests::payloads`, checks what rclpy publishes to it, answers or sends pings.
//!
//! Usage: interop_probe MODE [--ros-args ...], MODE one of publish, subscribe, pong,
//! ping, serve, follow_clock, trigger_server, trigger_client. Prints one JSON summary
//! line on stdout.

use anyhow::{Context, Result, bail};
use auv_msgs::RosMessage;
use auv_msgs::std_msgs::{Float64MultiArray, UInt32};
use auv_msgs::std_srvs::{Trigger, TriggerRequest, TriggerResponse};
use auv_runtime::{NodeConfig, ParamSpec, Publisher, RosNode, qos};
use auv_tests::payloads;
use std::time::{Duration, Instant};

const USAGE: &str = "usage: interop_probe \
publish|subscribe|pong|ping|serve|follow_clock|trigger_server|trigger_client \
[--ros-args -p count:=N -p rate_hz:=R -p wait_s:=S -p poll:=B -p call_timeout_s:=T]";

fn main() -> Result<()> {
    let mut node = RosNode::from_env(NodeConfig {
        name: "interop_probe",
        namespace: "/",
        params: vec![
            ParamSpec::integer("count", 50, "messages (or pings) to send or expect")
                .range(1.0, 1e6),
            ParamSpec::double("rate_hz", 10.0, "publish rate [Hz]").range(0.1, 1000.0),
            ParamSpec::double("wait_s", 20.0, "how long to wait for peers [s]").range(0.0, 600.0),
            ParamSpec::bool(
                "poll",
                false,
                "trigger_server: poll between 1 ms sleeps instead of awaiting",
            ),
            ParamSpec::double("call_timeout_s", 2.0, "trigger_client: limit per call [s]")
                .range(0.001, 600.0),
        ],
    })?;
    let mode = node.user_args().first().cloned().unwrap_or_default();
    let summary = match mode.as_str() {
        "publish" => publish(&mut node)?,
        "subscribe" => subscribe(&mut node)?,
        "pong" => pong(&mut node)?,
        "ping" => ping(&mut node)?,
        "serve" => serve(&mut node)?,
        "follow_clock" => follow_clock(&node)?,
        "trigger_server" => trigger_server(&mut node)?,
        "trigger_client" => trigger_client(&mut node)?,
        "--help" | "-h" => {
            println!("{USAGE}");
            return Ok(());
        }
        other => bail!("unknown mode {other:?}\n{USAGE}"),
    };
    println!("{summary}");
    node.shutdown(Duration::from_millis(500));
    Ok(())
}

/// Waits until every publisher has a subscriber, or the wait runs out.
fn wait_for_subscribers(node: &RosNode, counts: &[&dyn Fn() -> usize]) -> Result<()> {
    let deadline = Instant::now() + Duration::from_secs_f64(node.param_f64("wait_s")?);
    while counts.iter().any(|c| c() == 0) {
        if Instant::now() > deadline || node.stop().is_requested() {
            bail!("no subscriber appeared for some topics within wait_s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // Matching is per direction; give the other side's reader a moment too.
    std::thread::sleep(Duration::from_millis(500));
    Ok(())
}

fn publish(node: &mut RosNode) -> Result<serde_json::Value> {
    let scan = node.publisher("sonar/scan", qos::reliable(10))?;
    let small = node.publisher("camera/image_small", qos::sensor_data())?;
    let large = node.publisher("camera/image_large", qos::sensor_data())?;
    let odom = node.publisher("ground_truth/odometry", qos::reliable(10))?;
    let twist = node.publisher("dvl/twist", qos::reliable(10))?;
    let imu = node.publisher("imu/data", qos::reliable(10))?;
    let setpoints = node.publisher("thrusters/setpoints", qos::reliable(10))?;
    let clock = node.publisher("/clock", qos::reliable(10))?;
    {
        let n: &RosNode = node;
        wait_for_subscribers(
            n,
            &[
                &|| scan.subscription_count(n),
                &|| small.subscription_count(n),
                &|| large.subscription_count(n),
                &|| odom.subscription_count(n),
                &|| twist.subscription_count(n),
                &|| imu.subscription_count(n),
                &|| setpoints.subscription_count(n),
                &|| clock.subscription_count(n),
            ],
        )?;
    }
    let count = node.param_i64("count")? as u32;
    let period = Duration::from_secs_f64(1.0 / node.param_f64("rate_hz")?);
    let start = Instant::now();
    for k in 0..count {
        if node.stop().is_requested() {
            break;
        }
        scan.publish(payloads::laser_scan(k))?;
        small.publish(payloads::image(k, 320, 240))?;
        large.publish(payloads::image(k, 640, 480))?;
        odom.publish(payloads::odometry(k))?;
        twist.publish(payloads::twist_stamped(k))?;
        imu.publish(payloads::imu(k))?;
        setpoints.publish(payloads::setpoints(k))?;
        clock.publish(payloads::clock(k))?;
        let next = start + period * (k + 1);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    Ok(serde_json::json!({ "sent": count }))
}

/// Counts messages equal to their payload, and lists those that are not.
struct Check<M: RosMessage + PartialEq> {
    expected: fn(u32) -> M,
    stamp: fn(&M) -> i32,
    ok: u32,
    bad: Vec<String>,
}

impl<M: RosMessage + PartialEq> Check<M> {
    fn take(&mut self, m: M) {
        let k = (self.stamp)(&m);
        if k >= 0 && m == (self.expected)(k as u32) {
            self.ok += 1;
        } else {
            self.bad.push(format!("{m:?}"));
        }
    }
}

fn subscribe(node: &mut RosNode) -> Result<serde_json::Value> {
    let setpoints =
        node.subscriber::<Float64MultiArray>("thrusters/setpoints", qos::reliable(10))?;
    let twist = node.subscriber("dvl/twist", qos::reliable(10))?;
    let ready = node.publisher::<UInt32>("probe/ready", qos::latched())?;
    ready.publish(UInt32 { data: 1 })?;
    let count = node.param_i64("count")? as u32;
    let mut sp = Check {
        expected: payloads::setpoints,
        stamp: |m| m.data.first().map_or(-1, |d| *d as i32),
        ok: 0,
        bad: vec![],
    };
    let mut tw = Check {
        expected: payloads::twist_stamped,
        stamp: |m| m.header.stamp.sec,
        ok: 0,
        bad: vec![],
    };
    let deadline = Instant::now() + Duration::from_secs_f64(node.param_f64("wait_s")?);
    while (sp.ok + sp.bad.len() as u32) < count || (tw.ok + tw.bad.len() as u32) < count {
        if Instant::now() > deadline || node.stop().is_requested() {
            break;
        }
        let mut idle = true;
        while let Some(m) = setpoints.try_recv()? {
            sp.take(m);
            idle = false;
        }
        while let Some(m) = twist.try_recv()? {
            tw.take(m);
            idle = false;
        }
        if idle {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    Ok(serde_json::json!({
        "setpoints_ok": sp.ok, "twist_ok": tw.ok, "bad": ([sp.bad, tw.bad].concat()),
    }))
}

fn pong(node: &mut RosNode) -> Result<serde_json::Value> {
    let ping = node.subscriber::<Float64MultiArray>("ping", qos::reliable(10))?;
    let pong: Publisher<Float64MultiArray> = node.publisher("pong", qos::reliable(10))?;
    let mut answered = 0u64;
    let result = node.run_until_stopped(async {
        loop {
            let m = ping.recv().await?;
            pong.publish(m)?;
            answered += 1;
        }
        #[allow(unreachable_code)]
        Ok::<(), anyhow::Error>(())
    });
    if let Some(Err(e)) = result {
        return Err(e);
    }
    Ok(serde_json::json!({ "answered": answered }))
}

fn ping(node: &mut RosNode) -> Result<serde_json::Value> {
    let ping: Publisher<Float64MultiArray> = node.publisher("ping", qos::reliable(10))?;
    let pong = node.subscriber::<Float64MultiArray>("pong", qos::reliable(10))?;
    {
        let n: &RosNode = node;
        wait_for_subscribers(n, &[&|| ping.subscription_count(n)])?;
    }
    let count = node.param_i64("count")? as u32;
    let mut rtts_us = Vec::new();
    let mut lost = 0;
    node.run_until_stopped(async {
        // Warm-up round trips (first ones pay for discovery of the reverse path).
        for seq in 0..count + 10 {
            let sent = Instant::now();
            ping.publish(Float64MultiArray::vector("seq", vec![seq as f64]))?;
            loop {
                match pong.recv_timeout(Duration::from_secs(1)).await? {
                    Some(m) if m.data.first() == Some(&(seq as f64)) => {
                        if seq >= 10 {
                            rtts_us.push(sent.elapsed().as_secs_f64() * 1e6);
                        }
                        break;
                    }
                    Some(_) => continue,
                    None => {
                        lost += 1;
                        break;
                    }
                }
            }
        }
        Ok::<(), anyhow::Error>(())
    })
    .context("interrupted")??;
    rtts_us.sort_by(f64::total_cmp);
    let pct = |p| percentile(&rtts_us, p);
    Ok(
        serde_json::json!({ "n": rtts_us.len(), "lost": lost, "median_us": pct(0.5), "p99_us": pct(0.99) }),
    )
}

/// The `p` quantile (0..=1) of sorted values, NaN when there are none.
fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted
        .get(((sorted.len() as f64 - 1.0) * p).round() as usize)
        .copied()
        .unwrap_or(f64::NAN)
}

fn serve(node: &mut RosNode) -> Result<serde_json::Value> {
    let beat: Publisher<UInt32> = node.publisher("heartbeat", qos::reliable(10))?;
    let mut k = 0;
    node.run_until_stopped(async {
        loop {
            beat.publish(UInt32 { data: k })?;
            log::info!("heartbeat {k}, count = {}", node.param_i64("count")?);
            k += 1;
            smol::Timer::after(Duration::from_millis(500)).await;
        }
        #[allow(unreachable_code)]
        Ok::<(), anyhow::Error>(())
    });
    Ok(serde_json::json!({ "beats": k, "count": node.param_i64("count")? }))
}

/// Waits for sim time to reach `count` seconds (run with `-p use_sim_time:=true`).
fn follow_clock(node: &RosNode) -> Result<serde_json::Value> {
    let target_ns = node.param_i64("count")? * 1_000_000_000;
    let clock = node.clock().clone();
    node.run_until_stopped(clock.sleep_until(target_ns))
        .context("interrupted")?;
    log::info!("sim time reached {:?}", clock.now());
    Ok(serde_json::json!({ "sim": clock.is_sim(), "now_ns": clock.now_nanos() }))
}

/// Serves `~/trigger` (std_srvs/Trigger) for `count` calls, answering the k-th with
/// success and "call k". `-p poll:=true` polls between 1 ms sleeps, as a fixed-rate
/// control loop would; otherwise it awaits each request. Gives up after `wait_s`.
fn trigger_server(node: &mut RosNode) -> Result<serde_json::Value> {
    let server = node.service_server::<Trigger>("~/trigger")?;
    let count = node.param_i64("count")? as u32;
    let poll = node.param_bool("poll")?;
    let deadline = Instant::now() + Duration::from_secs_f64(node.param_f64("wait_s")?);
    let mut served = 0u32;
    let mut answer = |_: TriggerRequest| {
        served += 1;
        TriggerResponse {
            success: true,
            message: format!("call {served}"),
        }
    };
    let mut polls = 0u64;
    if poll {
        let mut done = 0;
        while done < count && Instant::now() < deadline && !node.stop().is_requested() {
            polls += 1;
            match server.serve_pending(&mut answer)? {
                0 => std::thread::sleep(Duration::from_millis(1)),
                n => done += n as u32,
            }
        }
    } else {
        node.run_until_stopped(async {
            for _ in 0..count {
                let serve = async { Some(server.serve_one(&mut answer).await) };
                let give_up = async {
                    smol::Timer::at(deadline).await;
                    None
                };
                match smol::future::or(serve, give_up).await {
                    Some(result) => result?,
                    None => break,
                }
            }
            Ok::<(), anyhow::Error>(())
        })
        .transpose()?;
    }
    // The last response is only queued: dropping the server with this function's
    // scope, before main's linger, would drop it unsent (a client timeout).
    std::thread::sleep(Duration::from_millis(500));
    Ok(serde_json::json!({
        "service": server.service(), "served": served, "poll": poll, "polls": polls,
    }))
}

/// Calls service `trigger` (remap it to the server's name) `count` times, one at a
/// time, checking the k-th answer is "call k". Waits up to `wait_s` for the server
/// first (`wait_s:=0` calls at once, to show a call timing out).
fn trigger_client(node: &mut RosNode) -> Result<serde_json::Value> {
    let mut client = node.service_client::<Trigger>("trigger")?;
    let wait = Duration::from_secs_f64(node.param_f64("wait_s")?);
    let timeout = Duration::from_secs_f64(node.param_f64("call_timeout_s")?);
    let count = node.param_i64("count")? as u32;
    let (mut rtts_us, mut bad) = (Vec::new(), Vec::new());
    let n: &RosNode = node;
    let waited = Instant::now();
    n.run_until_stopped(async {
        if !wait.is_zero() {
            client.wait_for_service(n, wait).await?;
        }
        log::info!("{} matched after {:?}", client.service(), waited.elapsed());
        for k in 1..=count {
            let sent = Instant::now();
            let response = client
                .call(TriggerRequest::default(), timeout)
                .await
                .with_context(|| format!("call {k} of {count}"))?;
            rtts_us.push(sent.elapsed().as_secs_f64() * 1e6);
            if !(response.success && response.message == format!("call {k}")) {
                bad.push(format!("call {k}: {response:?}"));
            }
        }
        Ok::<(), anyhow::Error>(())
    })
    .context("interrupted")??;
    let first_us = rtts_us.first().copied().unwrap_or(f64::NAN);
    rtts_us.sort_by(f64::total_cmp);
    let pct = |p| percentile(&rtts_us, p);
    Ok(serde_json::json!({
        "service": client.service(), "calls": rtts_us.len(), "bad": bad,
        "first_us": first_us, "median_us": pct(0.5), "p99_us": pct(0.99), "max_us": pct(1.0),
    }))
}
