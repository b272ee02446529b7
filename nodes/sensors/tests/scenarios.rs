//! Every shipped scenario and vehicle file carries sensor and appearance sections the
//! sensor models accept, and a randomised scenario really varies per episode.

use auv_sensors::camera::{Appearance, CameraConfig};
use auv_sensors::sonar::{Sonar, SonarConfig};
use auv_sim::Scenario;

#[test]
fn shipped_scenarios_have_valid_sensor_sections() {
    let dir = auv_tests::harness::repo_root().join("scenarios");
    let mut randomised = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "yaml") {
            continue;
        }
        let scenario = Scenario::load(&path).unwrap();
        let sensors = &scenario.vehicle.sensors;
        let sonar = SonarConfig::from_yaml(&sensors["sonar"]).unwrap();
        Sonar::new(sonar).unwrap();
        CameraConfig::from_sensors(sensors).unwrap();
        let look = Appearance::from_mapping(&scenario.spec.appearance)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if look.for_episode(1).water != look.for_episode(2).water {
            randomised += 1;
        }
    }
    assert!(
        randomised >= 1,
        "pipeline_s_curve randomises its water per episode"
    );
}
