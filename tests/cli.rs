//! The built binary: `check`, `simulate`, and bad input exiting 2 with the
//! key in the message.

mod common;

use std::process::Command;

fn envelope() -> Command {
    common::envelope_bin()
}

/// Run `cmd`, asserting success; returns stdout.
fn succeed(cmd: &mut Command) -> Vec<u8> {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn check_prints_derived_quantities_as_json() {
    let stdout = succeed(
        envelope()
            .args(["check", "--json", "--config"])
            .arg(common::config_path("mars")),
    );
    let v: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    assert!((v["total_mass_kg"].as_f64().unwrap() - 611.0).abs() < 1e-9);
    assert!((v["footprint_radius_m"].as_f64().unwrap() - 1.276).abs() < 1e-9);
    let tips = &v["static_tip_angle_deg"];
    let leg = tips["leg_downhill"]["angle_deg"].as_f64().unwrap();
    let between = tips["between_legs_downhill"]["angle_deg"].as_f64().unwrap();
    let h = v["cg_height_m"].as_f64().unwrap();
    assert!((leg - (1.276f64 / h).atan().to_degrees()).abs() < 1e-9);
    assert!((between - (0.638f64 / h).atan().to_degrees()).abs() < 1e-6);
    assert_eq!(
        tips["between_legs_downhill"]["downhill_azimuth_deg"].as_f64(),
        Some(60.0)
    );
}

#[test]
fn simulate_writes_result_timeseries_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let stdout = succeed(
        envelope()
            .args(["simulate", "--config"])
            .arg(common::config_path("mars"))
            .args(["--set", "touchdown.horizontal_velocity_mps=0.5", "--out"])
            .arg(dir.path()),
    );
    let stdout = String::from_utf8_lossy(&stdout);
    assert!(
        stdout.contains("stable") && stdout.contains("peak g"),
        "{stdout}"
    );
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("result.json")).unwrap())
            .unwrap();
    for key in [
        "outcome",
        "tip_over",
        "stroke_exceedance",
        "body_contact",
        "over_g",
        "sliding",
        "unsettled",
        "margin_tip_over",
        "margin_stroke_exceedance",
        "margin_body_contact",
        "margin_over_g",
        "margin_sliding",
        "margin_any",
        "tip_energy_margin_j",
        "tip_time_s",
        "net_slide_m",
        "max_stroke_fraction",
        "min_stability_margin_m",
        "min_stability_margin_deg",
        "peak_cg_accel_g",
        "min_body_clearance_m",
        "final_tilt_deg",
        "settle_time_s",
        "energy_error_fraction",
        "steps",
        "simulated_time_s",
    ] {
        assert!(result.get(key).is_some(), "result.json lacks {key}");
    }
    assert_eq!(result["outcome"], "stable");
    for f in [
        "timeseries.parquet",
        "cg_acceleration.svg",
        "cg_acceleration.png",
        "main_strut.svg",
        "main_strut.png",
    ] {
        let meta = std::fs::metadata(dir.path().join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(meta.len() > 1000, "{f} is empty");
    }
}

fn bad(sets: &[&str], needle: &str) {
    let mut cmd = envelope();
    cmd.args(["simulate", "--config"])
        .arg(common::config_path("mars"));
    for s in sets {
        cmd.args(["--set", s]);
    }
    let dir = tempfile::tempdir().unwrap();
    let out = cmd.arg("--out").arg(dir.path()).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{sets:?}: {stderr}");
    assert!(stderr.contains(needle), "{sets:?}: {stderr}");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace"),
        "{stderr}"
    );
    assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
}

#[test]
fn bad_configs_exit_2_naming_the_key() {
    bad(&["body.mas_kg=3"], "mas_kg");
    bad(&["body.mass_kg=-600"], "body.mass_kg");
    bad(
        &["touchdown.vertical_velocity_mps=fast"],
        "touchdown.vertical_velocity_mps",
    );
    bad(&["soil.model=mud"], "soil.model");
    // A touchdown moving away from the surface, and a step past the
    // explicit-stability limit.
    bad(
        &["touchdown.vertical_velocity_mps=-3"],
        "touchdown.vertical_velocity_mps",
    );
    bad(
        &["simulation.dt_s=0.05", "simulation.accel_filter_hz=0"],
        "simulation.dt_s",
    );
    bad(
        &[
            "soil.model=pressure_cutoff",
            "soil.cutoff_pressure_pa=3e6",
            "soil.cutoff_depth_m=0.002",
            "soil.unloading_stiffness_n_per_m=3e7",
        ],
        "soil.unloading_stiffness_n_per_m",
    );
    bad(&["gear.leg.footpad_m=[1.28, 0.0, 0.9]"], "footpad_m");
    bad(&["footpad.tilt_limit_deg=95"], "footpad.tilt_limit_deg");
    bad(
        &["gear.leg.main_strut.compression_stages=[{crush_load_n=3000.0, end_stroke_m=0.2}, {crush_load_n=4000.0, end_stroke_m=0.1}]"],
        "compression_stages.1.end_stroke_m",
    );
    // A gear-analysis file given to the landing commands names the one
    // command that runs it.
    for command in [&["simulate"][..], &["run"], &["boundary"]] {
        let dir = tempfile::tempdir().unwrap();
        let out = envelope()
            .args(command)
            .arg("--config")
            .arg(common::config_path("lm-cantilever-gear"))
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{command:?}: {stderr}");
        assert!(stderr.contains("`envelope gear`"), "{command:?}: {stderr}");
    }
    let out = envelope()
        .args(["check", "--config", "/nonexistent.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = envelope()
        .args(["check", "--no-such-flag"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// A small campaign whose `[requirements]` are not met exits 1 and names
/// the requirement; `simulate --from DIR --sample ID` replays a row of it
/// from the embedded config, reproducing the row exactly.
#[test]
fn requirements_exit_1_and_rows_replay_by_id() {
    use arrow::array::{Array, Float64Array, UInt64Array};
    let dir = tempfile::tempdir().unwrap();
    let out = envelope()
        .arg("--config")
        .arg(common::config_path("mars"))
        .args([
            "--samples",
            "12",
            "--quiet",
            "--set",
            "simulation.max_time_s=3",
            "--set",
            "requirements.p_safe_lower_95_min=0.999",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("requirements.p_safe_lower_95_min") && stdout.contains("NOT MET"),
        "{stdout}"
    );
    // Each file written is listed once.
    let wrote: Vec<&str> = stdout.lines().filter(|l| l.contains("  wrote ")).collect();
    assert!(
        wrote.iter().any(|l| l.ends_with("runs.parquet")),
        "{stdout}"
    );
    for (k, l) in wrote.iter().enumerate() {
        assert!(!wrote[..k].contains(l), "listed twice: {l}\n{stdout}");
    }
    let replay = dir.path().join("one");
    succeed(
        envelope()
            .args(["simulate", "--from"])
            .arg(dir.path())
            .args(["--sample", "7", "--out"])
            .arg(&replay),
    );
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(replay.join("result.json")).unwrap())
            .unwrap();
    let (_, batches) = common::read_parquet(&dir.path().join("runs.parquet"));
    let b = &batches[0];
    let ids = b.column_by_name("sample_id").unwrap();
    let ids = ids.as_any().downcast_ref::<UInt64Array>().unwrap();
    let row = (0..ids.len()).find(|&i| ids.value(i) == 7).unwrap();
    for column in [
        "max_stroke_fraction",
        "peak_cg_accel_g",
        "margin_tip_over",
        "margin_any",
        "net_slide_m",
        "min_body_clearance_m",
    ] {
        let c = b.column_by_name(column).unwrap();
        let c = c.as_any().downcast_ref::<Float64Array>().unwrap();
        assert_eq!(
            result[column].as_f64(),
            Some(c.value(row)),
            "{column} of row 7"
        );
    }
    // A runs.parquet whose embedded config was changed (one digit of the
    // body mass) is refused, naming it, not replayed as another lander.
    let runs = dir.path().join("runs.parquet");
    let mut bytes = std::fs::read(&runs).unwrap();
    let at = bytes
        .windows(8)
        .position(|w| w == b"mass_kg ")
        .expect("the embedded config names mass_kg");
    let digit = at + bytes[at..].iter().position(u8::is_ascii_digit).unwrap();
    bytes[digit] = if bytes[digit] == b'9' {
        b'8'
    } else {
        bytes[digit] + 1
    };
    std::fs::write(&runs, bytes).unwrap();
    let tampered = envelope()
        .args(["simulate", "--from"])
        .arg(dir.path())
        .args(["--sample", "7", "--out"])
        .arg(dir.path().join("two"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&tampered.stderr);
    assert_eq!(tampered.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("runs.parquet does not match"), "{stderr}");
    assert!(!dir.path().join("two").join("result.json").exists());
}

/// `check` refuses what the campaign would refuse before its first landing
/// (a non-finite number anywhere, naming key and index; a study section),
/// and `--threads` out of range exits 2 at once.
#[test]
fn check_validates_every_section_and_threads_are_bounded() {
    let check = |sets: &[&str]| {
        let mut cmd = envelope();
        cmd.args(["check", "--config"])
            .arg(common::config_path("mars"));
        for s in sets {
            cmd.args(["--set", s]);
        }
        cmd.output().unwrap()
    };
    for (set, key) in [
        ("body.cg_m=[0.0, nan, 0.4]", "`body.cg_m.1`"),
        (
            "body.clearance_points_m=[[nan, 0.0, 0.0]]",
            "`body.clearance_points_m.0.0`",
        ),
        (
            "dispersions.\"terrain.slope_deg\".max=inf",
            "terrain.slope_deg",
        ),
        ("envelope.3.x_bins=1000000000", "`envelope.3.x_bins`"),
        ("boundary.0.sett=1", "`boundary.0.sett`"),
        ("requirements.max_failure_probability.wobble=0.1", "wobble"),
        ("campaign.chunk_size=0", "`campaign.chunk_size`"),
    ] {
        let out = check(&[set]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {stderr}");
        assert!(stderr.contains(key), "{set}: {stderr}");
    }
    assert!(check(&[]).status.success());
    for t in ["0", "100000"] {
        let out = envelope()
            .arg("--config")
            .arg(common::config_path("mars"))
            .args(["--threads", t, "--samples", "4"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "--threads {t}");
    }
}

/// A landing that fails numerically is reported by the stage that failed,
/// with what cures it. An energy limit no landing can meet makes every
/// landing an `energy_balance` failure: the terminal summary,
/// `summary.json` and `report.html` count them under that stage, say to
/// lower the step and give the commands that replay the first of them, and
/// the replay prints the stage, the time and the same advice. Every stage
/// docs/outcomes.md lists has its advice, and only those where the step is too
/// coarse for the model say to lower it (a contact or friction solve that
/// did not converge can fail at smaller steps too).
#[test]
fn numerical_failures_are_reported_per_stage_with_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("numeric");
    let run = common::small_campaign(
        &out,
        &["--set", "simulation.max_energy_error_fraction=1e-12"],
    )
    .output()
    .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let summary = common::summary(&out);
    let failed = summary["outcomes"]["numerical_failure"].as_u64().unwrap();
    assert_eq!(failed, 40, "{}", summary["outcomes"]);
    let stage = &summary["numerical_failures"]["energy_balance"];
    assert_eq!(stage["landings"].as_u64(), Some(failed), "{stage}");
    assert!(stage["advice"]
        .as_str()
        .unwrap()
        .contains("lower simulation.dt_s"));
    let replay = stage["replay"].as_array().unwrap();
    assert_eq!(replay.len(), envelope::envelope::STAGE_SAMPLES);
    assert!(
        replay[0].as_str().unwrap().ends_with("--sample 0"),
        "{replay:?}"
    );
    assert!(
        stdout.contains("40 landings failed numerically in energy_balance"),
        "{stdout}"
    );
    // The replay says where and when it failed, and what to do.
    let replayed = succeed(
        envelope()
            .args(["simulate", "--from"])
            .arg(&out)
            .args(["--sample", "0", "--out"])
            .arg(dir.path().join("replay")),
    );
    let replayed = String::from_utf8_lossy(&replayed);
    assert!(
        replayed.contains("failed   in energy_balance at ")
            && replayed.contains("lower simulation.dt_s"),
        "{replayed}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<tr><td>energy_balance</td><td class=\"num\">40</td>"));
    // The list of stages in docs/outcomes.md is the code's.
    let readme =
        std::fs::read_to_string(env!("CARGO_MANIFEST_DIR").to_owned() + "/docs/outcomes.md")
            .unwrap()
            .replace('\n', " ");
    let list = readme
        .split("numerical failure: ")
        .nth(1)
        .and_then(|s| s.split("`panic`").next())
        .unwrap()
        .to_owned()
        + "`panic`";
    let named: Vec<&str> = list.split('`').skip(1).step_by(2).collect();
    let stages: Vec<&str> = envelope::landing::outcome::FAILURE_STAGES
        .iter()
        .map(|(s, _)| *s)
        .collect();
    assert_eq!(named, stages);
    for (stage, advice) in envelope::landing::outcome::FAILURE_STAGES {
        let coarse = ["energy_balance", "strut_loads", "soil_loads", "integrate"].contains(&stage);
        assert_eq!(
            advice.contains("lower simulation.dt_s"),
            coarse,
            "{stage}: {advice}"
        );
    }
}

/// The summary ranks the drivers of a mode only when the mode has enough
/// failures and enough safe landings for a regression to mean something
/// (`MIN_DRIVER_EVENTS` of each); on a 40-landing campaign some modes have
/// fewer, and are left out, while the others are ranked.
#[test]
fn drivers_are_ranked_only_for_modes_with_enough_events() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("drivers");
    let _ = common::small_campaign(&out, &[]).output().unwrap();
    let summary = common::summary(&out);
    let n = summary["landings"].as_u64().unwrap();
    let least = envelope::envelope::summary::MIN_DRIVER_EVENTS;
    let events = |mode: &str| -> u64 {
        if mode == "any_failure" {
            n - summary["safe"].as_u64().unwrap()
        } else {
            summary["modes"][mode].as_u64().unwrap()
        }
    };
    let drivers = summary["drivers"].as_object().unwrap();
    assert!(!drivers.is_empty(), "{summary}");
    for mode in drivers.keys() {
        let e = events(mode);
        assert!(e >= least && n - e >= least, "{mode}: {e} of {n} ranked");
        // What they were fitted on; fewer than ten failures per input are
        // said to give rough sizes, in the page too.
        let basis = &summary["driver_basis"][mode];
        let (fitted, inputs) = (
            basis["events"].as_u64().unwrap(),
            basis["inputs"].as_u64().unwrap(),
        );
        assert!(fitted >= least && inputs > 2, "{mode}: {basis}");
        let page = std::fs::read_to_string(out.join("report.html")).unwrap();
        let caveat = format!("{fitted} failures for {inputs} inputs");
        assert_eq!(
            page.contains(&caveat),
            fitted < 10 * inputs,
            "{mode}: {caveat}"
        );
    }
    // Some mode failed, but too rarely, so the rule is exercised.
    let modes = summary["modes"].as_object().unwrap();
    assert!(
        modes.keys().any(|m| (1..least).contains(&events(m))),
        "{}",
        summary["modes"]
    );
}
