"""Expected values of auv_bag's sample bag (nodes/bag/src/sample.rs), checked field by
field on messages decoded by any third-party reader (attribute access, arrays as any
sequence)."""

START_NS = 1_700_000_000_000_000_000
PERIOD_NS = 100_000_000
LATENCY_NS = 1_000_000

TYPES = {
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/girona500/ground_truth/odometry': 'nav_msgs/msg/Odometry',
    '/girona500/thrusters/setpoints': 'std_msgs/msg/Float64MultiArray',
    '/girona500/camera/image_raw': 'sensor_msgs/msg/Image',
    '/girona500/reward': 'auv_msgs/msg/Reward',
    '/tf': 'tf2_msgs/msg/TFMessage',
    '/girona500/episode/events': 'auv_msgs/msg/EpisodeEvent',
}


def counts(steps):
    """Messages per topic in a sample of `steps` steps."""
    c = {t: steps for t in TYPES}
    c['/girona500/episode/events'] = (steps + 4) // 5
    return c


def step_of(log_time_ns):
    offset = log_time_ns - START_NS - LATENCY_NS
    assert offset % PERIOD_NS == 0, log_time_ns
    return offset // PERIOD_NS


def check_stamp(stamp, i):
    t = START_NS + i * PERIOD_NS
    assert (stamp.sec, stamp.nanosec) == (t // 10**9, t % 10**9), (stamp, i)


def check(topic, msg, log_time_ns, publish_time_ns=None):
    """Asserts every field of `msg` (received on `topic` at `log_time_ns`)."""
    i = step_of(log_time_ns)
    x = float(i)
    if publish_time_ns is not None:
        assert publish_time_ns == START_NS + i * PERIOD_NS, (topic, publish_time_ns)
    if topic == '/clock':
        check_stamp(msg.clock, i)
    elif topic == '/girona500/ground_truth/odometry':
        check_stamp(msg.header.stamp, i)
        assert msg.header.frame_id == 'world'
        assert msg.child_frame_id == 'girona500/base_link'
        p = msg.pose.pose.position
        assert (p.x, p.y, p.z) == (0.5 * x, -x, -2.0), p
        q = msg.pose.pose.orientation
        assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
        cov = list(msg.pose.covariance)
        assert len(cov) == 36 and cov[0] == 0.25 and cov[35] == x and sum(cov[1:35]) == 0
        assert msg.twist.twist.linear.x == 0.125 * x
        assert list(msg.twist.covariance) == [0.0] * 36
    elif topic == '/girona500/thrusters/setpoints':
        assert [d.label for d in msg.layout.dim] == ['thrusters']
        assert (msg.layout.dim[0].size, msg.layout.dim[0].stride) == (5, 5)
        assert list(msg.data) == [0.25 * x, -0.25 * x, 0.0, 0.0, 0.5]
    elif topic == '/girona500/camera/image_raw':
        check_stamp(msg.header.stamp, i)
        assert msg.header.frame_id == 'girona500/camera'
        assert (msg.height, msg.width, msg.encoding, msg.is_bigendian, msg.step) == \
            (3, 4, 'rgb8', 0, 12)
        assert list(bytes(msg.data)) == [(i * 7 + j) % 256 for j in range(36)]
    elif topic == '/girona500/reward':
        check_stamp(msg.header.stamp, i)
        assert msg.total == 0.25 + 0.25 * x
        assert [(t.name, t.value) for t in msg.terms] == [('alive', 0.25), ('velocity', 0.25 * x)]
    elif topic == '/tf':
        assert len(msg.transforms) == 1
        t = msg.transforms[0]
        check_stamp(t.header.stamp, i)
        assert (t.header.frame_id, t.child_frame_id) == ('world', 'girona500/base_link')
        v = t.transform.translation
        assert (v.x, v.y, v.z) == (0.5 * x, -x, -2.0)
        assert t.transform.rotation.w == 1.0
    elif topic == '/girona500/episode/events':
        assert i % 5 == 0
        check_stamp(msg.header.stamp, i)
        assert (msg.kind, msg.waypoint_index, msg.episode_id) == ((i // 5) % 6, i, 3)
    else:
        raise AssertionError(f'unexpected topic {topic}')
