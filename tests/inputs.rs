//! Inputs that mean what they say, and bounds on every input that could
//! exhaust a machine (issue 45): each refused by `envelope check` (as by
//! every command, which validates the same way) with exit 2, naming its
//! key and the limit.

mod common;

use std::path::Path;

/// `envelope check --config CONFIG --set SET...`: the exit code and stderr.
fn check(config: &Path, sets: &[&str]) -> (Option<i32>, String) {
    let mut cmd = common::envelope_bin();
    cmd.arg("check").arg("--config").arg(config);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = cmd.output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Refused with exit 2, the message naming `key` and each of `words`.
fn refused(config: &Path, sets: &[&str], key: &str, words: &[&str]) {
    let (code, stderr) = check(config, sets);
    assert_eq!(code, Some(2), "{sets:?} accepted: {stderr}");
    assert!(stderr.contains(key), "{sets:?}: {key} not named: {stderr}");
    for w in words {
        assert!(stderr.contains(w), "{sets:?}: no {w:?} in {stderr}");
    }
}

/// A table written as an array was read by position (`campaign = [300,
/// 1]` as samples and seed, the sampler and box silently dropped;
/// `environment = [9.81]` as gravity): refused, naming the key.
#[test]
fn a_table_given_as_an_array_is_refused() {
    let mars = common::config_path("mars");
    assert_eq!(check(&mars, &[]).0, Some(0));
    refused(&mars, &["campaign=[50, 9]"], "`campaign`", &["array"]);
    refused(&mars, &["environment=[9.81]"], "`environment`", &["array"]);
    refused(
        &mars,
        &["campaign.subset=[100]"],
        "`campaign.subset`",
        &["array"],
    );
}

/// A field of another distribution is refused (a `normal` with bounds
/// ran untruncated), pointing at the distribution that has it.
#[test]
fn a_distribution_takes_only_its_own_fields() {
    let mars = common::config_path("mars");
    refused(
        &mars,
        &["dispersions.\"touchdown.vertical_velocity_mps\"={distribution=\"normal\", mean=2.4, std=0.4, min=2.0, max=2.8}"],
        "dispersions.\"touchdown.vertical_velocity_mps\".min",
        &["truncated_normal"],
    );
}

/// `name` names the output folder: a path in it would write outside
/// `envelopes/`.
#[test]
fn a_name_that_is_a_path_is_refused() {
    let mars = common::config_path("mars");
    for name in ["../../x", "/tmp/x", "a/b", ".."] {
        refused(
            &mars,
            &[&format!("name=\"{name}\"")],
            "`name`",
            &["plain file name"],
        );
    }
    assert_eq!(check(&mars, &["name=\"mars-2\""]).0, Some(0));
}

/// A landing's steps, its settle hold and its recorded rows are bounded.
#[test]
fn a_landing_is_bounded() {
    let mars = common::config_path("mars");
    refused(
        &mars,
        &["simulation.max_time_s=1e6"],
        "simulation.max_time_s",
        &["at most 1e7"],
    );
    refused(
        &mars,
        &["simulation.settle_hold_s=1e300"],
        "simulation.settle_hold_s",
        &["at most 60 s"],
    );
    refused(
        &mars,
        &["simulation.max_time_s=300"],
        "simulation.record_interval_s",
        &["at most 2.5e5"],
    );
}

/// Envelope cells, a boundary's tolerance and a gear analysis's steps are
/// bounded (a 1000 x 1000 envelope took 600 MB; a tolerance of 1e-16 never
/// stopped; a 1e-12 m gear step grew past 3 GB).
#[test]
fn studies_are_bounded() {
    let mars = common::config_path("mars");
    refused(
        &mars,
        &["envelope=[{x=\"touchdown.vertical_velocity_mps\", y=\"touchdown.horizontal_velocity_mps\", x_bins=1000, y_bins=1000}]"],
        "envelope.0",
        &["1000000 cells", "at most 40000"],
    );
    refused(
        &mars,
        &["boundary.0.tolerance=1e-16"],
        "boundary.0.tolerance",
        &["1e-6"],
    );
    let gear = common::config_path("lm-cantilever-gear");
    assert_eq!(check(&gear, &[]).0, Some(0));
    refused(
        &gear,
        &["gear_analysis.step_m=1e-12"],
        "gear_analysis.step_m",
        &["at most 1e5"],
    );
}

/// A chain of 100 `extends` is refused once (it overflowed the stack at
/// 14,000), and so is a config that is not a regular file (an endless
/// device read 9 GB in 5 s).
#[test]
fn config_files_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let mars = common::config_path("mars");
    std::fs::write(
        dir.path().join("c0.toml"),
        format!("extends = {:?}\n", mars.display().to_string()),
    )
    .unwrap();
    for k in 1..=100 {
        std::fs::write(
            dir.path().join(format!("c{k}.toml")),
            format!("extends = \"c{}.toml\"\n", k - 1),
        )
        .unwrap();
    }
    assert_eq!(check(&dir.path().join("c50.toml"), &[]).0, Some(0));
    let (code, stderr) = check(&dir.path().join("c100.toml"), &[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("a chain of extends longer than 64"),
        "{stderr}"
    );
    assert!(stderr.len() < 2000, "said once: {stderr}");
    refused(
        Path::new("/dev/zero"),
        &[],
        "/dev/zero",
        &["not a regular file"],
    );
    std::fs::write(dir.path().join("dev.toml"), "extends = \"/dev/zero\"\n").unwrap();
    refused(
        &dir.path().join("dev.toml"),
        &[],
        "/dev/zero",
        &["not a regular file"],
    );
}

/// Two envelopes whose names give one figure file would overwrite each
/// other's figure: refused, naming both.
#[test]
fn colliding_figure_names_are_refused() {
    let mars = common::config_path("mars");
    refused(
        &mars,
        &["envelope=[{name=\"tip-over!\", x=\"touchdown.vertical_velocity_mps\"}, {name=\"tip over?\", x=\"touchdown.vertical_velocity_mps\"}]"],
        "envelope.1.name",
        &["tip-over!", "envelope_tip_over.svg"],
    );
}

/// `aggregate` on a folder that is not there says so and creates nothing.
#[test]
fn aggregate_of_a_missing_folder_creates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nothing");
    let out = common::envelope_bin()
        .arg("aggregate")
        .arg(&missing)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no manifest.json"));
    assert!(!missing.exists());
}

/// A soil whose forces would overflow the step (a cohesion or density of
/// 1e250 sank the pads with no force and no flag) is refused up front,
/// naming the key that makes it; a rock-hard but real one is not.
#[test]
fn an_overflowing_soil_is_refused() {
    let mars = common::config_path("mars");
    for key in ["cohesion_pa", "density_kg_m3"] {
        refused(
            &mars,
            &[&format!("soil.{key}=1e250")],
            &format!("`soil.{key}`"),
            &["no soil holds", "rigid"],
        );
    }
    assert_eq!(check(&mars, &["soil.cohesion_pa=1e6"]).0, Some(0));
}
