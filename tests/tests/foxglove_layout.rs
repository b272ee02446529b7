//! docs/foxglove_layout.json names only topics the graph publishes and, in its plots,
//! only fields their message types have: checked against the sample bags' topics and
//! the types' .msg definitions, so a renamed topic or field breaks this test rather
//! than the layout silently showing nothing.

use auv_bag::BagReader;
use std::collections::BTreeMap;
use std::path::Path;

/// Topics the sample bags do not hold because the graph publishes them on request.
const ON_REQUEST: [(&str, &str); 1] = [(
    "/girona500/hough/debug_image",
    "sensor_msgs/msg/Image", // reward_node debug_image:=true
)];

fn strings(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) => out.push(s.clone()),
        serde_json::Value::Array(a) => a.iter().for_each(|x| strings(x, out)),
        serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| {
            out.push(k.clone());
            strings(x, out)
        }),
        _ => {}
    }
}

#[test]
fn every_topic_and_plotted_field_of_the_foxglove_layout_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut types: BTreeMap<String, String> = ON_REQUEST
        .iter()
        .map(|(t, ty)| (t.to_string(), ty.to_string()))
        .collect();
    for bag in ["bags/obstacle_stochastic", "bags/pipeline_straight"] {
        let report = BagReader::open(&root.join(bag))
            .unwrap()
            .summarize()
            .unwrap();
        for t in report.topics {
            types.insert(t.name, t.type_name);
        }
    }
    let text = std::fs::read_to_string(root.join("docs/foxglove_layout.json")).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut all = Vec::new();
    strings(&layout, &mut all);
    let paths: Vec<&String> = all
        .iter()
        .filter(|s| s.starts_with("/girona500/"))
        .collect();
    assert!(paths.len() >= 15, "only {} topic paths found", paths.len());
    for path in paths {
        let (topic, field) = match path.split_once('.') {
            Some((t, f)) => (t, Some(f)),
            None => (path.as_str(), None),
        };
        let ty = types
            .get(topic)
            .unwrap_or_else(|| panic!("layout names {topic}, which the graph does not publish"));
        let Some(field) = field else { continue };
        let name = field.split(['.', '[']).next().unwrap();
        let definition = auv_msgs::schema::definition(ty).unwrap();
        let has_field = definition.lines().any(|line| {
            let mut words = line.split_whitespace();
            words.next().is_some_and(|w| !w.starts_with('#')) && words.next() == Some(name)
        });
        assert!(
            has_field,
            "layout plots {path}, but {ty} has no field {name}"
        );
    }
}
