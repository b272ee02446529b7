//! The headless command line a vehicle engineer uses: final state as JSON, the
//! trajectory as CSV, and clear refusals.

use std::process::Command;

const SIM: &str = env!("CARGO_BIN_EXE_girona_sim");

fn run(args: &[&str]) -> std::process::Output {
    Command::new(SIM)
        .args(args)
        .output()
        .expect("girona_sim runs")
}

#[test]
fn headless_json_gives_the_terminal_surge_speed() {
    let out = run(&[
        "--headless",
        "--duration",
        "60",
        "--setpoints",
        "1,1,0,0,0",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let u = v["body_velocity"]["u_m_s"].as_f64().unwrap();
    assert!(
        (u - (2.0 * 6.835e-5 * 1500.0f64.powi(2) / 148.0).sqrt()).abs() < 1e-3,
        "{u}"
    );
    // open_water starts facing east: forward is +x in ENU, below the surface is -z.
    let p = v["position_m"].as_array().unwrap();
    assert!(
        p[0].as_f64().unwrap() > 80.0 && p[2].as_f64().unwrap() < -10.0,
        "{p:?}"
    );
    assert_eq!(v["time_s"].as_f64().unwrap().round(), 60.0);
}

#[test]
fn headless_csv_has_a_row_per_control_step() {
    let path = std::env::temp_dir().join(format!("girona_turn_{}.csv", std::process::id()));
    let out = run(&[
        "--headless",
        "--duration",
        "10",
        "--setpoints=1,-1,0,0,0",
        "--csv",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let rows: Vec<&str> = text.lines().collect();
    assert!(rows[0].starts_with("t_s,x_m,y_m,z_m,roll_rad"));
    assert_eq!(rows.len(), 1 + 101, "header, t = 0 and 100 steps");
    let last: Vec<f64> = rows[101].split(',').map(|f| f.parse().unwrap()).collect();
    assert!(
        (last[12] + 0.541).abs() < 0.01,
        "ENU yaw rate turning to starboard: {}",
        last[12]
    );
}

#[test]
fn bad_input_is_refused_with_the_reason() {
    let cases: [(&[&str], &str); 4] = [
        (
            &[
                "--headless",
                "--duration",
                "1",
                "--setpoints",
                "1,nan,0,0,0",
            ],
            "setpoint 1 (surge_starboard) is NaN",
        ),
        (
            &["--headless", "--duration", "1", "--setpoints", "1,0"],
            "2 setpoints for 5 thrusters",
        ),
        (
            &[
                "--headless",
                "--duration",
                "1",
                "--setpoints",
                "0,0,0,0,0",
                "--world",
                "/no/such.yaml",
            ],
            "cannot read /no/such.yaml",
        ),
        (
            &["--headless", "--duration", "-3", "--setpoints", "0,0,0,0,0"],
            "--duration must be a non-negative",
        ),
    ];
    for (args, expected) in cases {
        let out = run(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

#[test]
fn node_help_lists_the_parameters() {
    let out = run(&["--help"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for p in [
        "scenario",
        "mode",
        "rate_factor",
        "setpoint_timeout_s",
        "auto_reset",
        "command_input",
    ] {
        assert!(text.contains(p), "{p} missing from --help:\n{text}");
    }
}
