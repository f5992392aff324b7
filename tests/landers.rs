//! The reference landers against their own documented design cases (issue:
//! reference landers a designer recognises). Each lander has a table of
//! corner cases taken from its design requirements, every one `stable`
//! with every margin positive, and a table of known deviations: cases the
//! model does not pass, each with the physical reason, checked to still
//! deviate (so that a change of the physics that mends one moves it back
//! into the design table).

mod common;

use envelope::landing::outcome::{LandingResult, Outcome};
use envelope::landing::simulate;

/// One design corner: what it is, where it comes from, and the `--set`
/// overrides on the lander's config that make it.
struct Case {
    name: &'static str,
    source: &'static str,
    sets: &'static [&'static str],
}

/// A case the model does not pass, and why.
struct Deviation {
    case: Case,
    outcome: Outcome,
    reason: &'static str,
}

/// The Apollo LM's touchdown design envelope (NASA TN D-6850, "10-7-4"):
/// 10 ft/s vertical alone, 7 ft/s with 4 ft/s horizontal, on effective
/// slopes to 12 deg, footpad friction 0.4 to 1.0, 3-sigma attitude 5.7 deg
/// and rates 6 deg/s; the relief that makes a 6 deg mean slope a 12 deg
/// effective one as a depression and as a protuberance under one pad.
const APOLLO_LM: &[Case] = &[
    Case {
        name: "10 ft/s vertical, level ground",
        source: "TN D-6850 Fig. 10",
        sets: &["touchdown.vertical_velocity_mps=3.05", "touchdown.horizontal_velocity_mps=0"],
    },
    Case {
        name: "7 ft/s vertical with 4 ft/s horizontal, level ground",
        source: "TN D-6850 Fig. 10",
        sets: &["touchdown.vertical_velocity_mps=2.13", "touchdown.horizontal_velocity_mps=1.22"],
    },
    Case {
        name: "7-4 drifting downhill on 12 deg, leg downhill, pads locked (friction 1.0)",
        source: "TN D-6850 Fig. 10 and p. 3",
        sets: &[
            "touchdown.vertical_velocity_mps=2.13",
            "touchdown.horizontal_velocity_mps=1.22",
            "terrain.slope_deg=12",
            "terrain.downhill_azimuth_deg=45",
            "touchdown.velocity_azimuth_deg=45",
            "soil.friction_coefficient=1.0",
        ],
    },
    Case {
        name: "7-4 drifting downhill on 12 deg, between legs downhill, pads locked",
        source: "TN D-6850 Fig. 10 and p. 3",
        sets: &[
            "touchdown.vertical_velocity_mps=2.13",
            "touchdown.horizontal_velocity_mps=1.22",
            "terrain.slope_deg=12",
            "terrain.downhill_azimuth_deg=0",
            "touchdown.velocity_azimuth_deg=0",
            "soil.friction_coefficient=1.0",
        ],
    },
    Case {
        name: "7-4 drifting downhill on 12 deg, leg downhill, sliding pads (friction 0.4)",
        source: "TN D-6850 Fig. 10 and p. 3",
        sets: &[
            "touchdown.vertical_velocity_mps=2.13",
            "touchdown.horizontal_velocity_mps=1.22",
            "terrain.slope_deg=12",
            "terrain.downhill_azimuth_deg=45",
            "touchdown.velocity_azimuth_deg=45",
            "soil.friction_coefficient=0.4",
        ],
    },
    Case {
        name: "10 ft/s vertical on 12 deg, leg downhill, pads locked",
        source: "TN D-6850 Fig. 10 and p. 3",
        sets: &[
            "touchdown.vertical_velocity_mps=3.05",
            "touchdown.horizontal_velocity_mps=0",
            "terrain.slope_deg=12",
            "terrain.downhill_azimuth_deg=45",
            "soil.friction_coefficient=1.0",
        ],
    },
    Case {
        name: "7-4 downhill on 12 deg, between legs downhill, pitched 5.7 deg and 6 deg/s toward downhill",
        source: "TN D-6850 Fig. 10, p. 3 and Fig. 12 (3-sigma attitude and rate)",
        sets: &[
            "touchdown.vertical_velocity_mps=2.13",
            "touchdown.horizontal_velocity_mps=1.22",
            "terrain.slope_deg=12",
            "terrain.downhill_azimuth_deg=0",
            "touchdown.velocity_azimuth_deg=0",
            "soil.friction_coefficient=1.0",
            "touchdown.pitch_deg=5.7",
            "touchdown.pitch_rate_dps=6",
        ],
    },
    Case {
        name: "7-4 downhill on 12 deg, between legs downhill, pitched 5.7 deg and 6 deg/s away from downhill",
        source: "TN D-6850 Fig. 10, p. 3 and Fig. 12",
        sets: &[
            "touchdown.vertical_velocity_mps=2.13",
            "touchdown.horizontal_velocity_mps=1.22",
            "terrain.slope_deg=12",
            "terrain.downhill_azimuth_deg=0",
            "touchdown.velocity_azimuth_deg=0",
            "soil.friction_coefficient=1.0",
            "touchdown.pitch_deg=-5.7",
            "touchdown.pitch_rate_dps=-6",
        ],
    },
    Case {
        name: "7-4 downhill on a 6 deg mean slope, a depression under the downhill pad (12 deg effective)",
        source: "TN D-6850 p. 3 (effective slope includes depressions); depth 4.24 m x (tan 12 - tan 6 deg) = 0.46 m, diameter 2 m an assumption",
        sets: &[
            "touchdown.vertical_velocity_mps=2.13",
            "touchdown.horizontal_velocity_mps=1.22",
            "terrain.slope_deg=6",
            "terrain.downhill_azimuth_deg=45",
            "touchdown.velocity_azimuth_deg=45",
            "soil.friction_coefficient=1.0",
            "terrain.features=[{kind=\"crater\", under_leg=0, diameter_m=2.0, depth_m=0.46, rim_height_m=0.0}]",
        ],
    },
];

/// The Viking Lander's corners of its design box (an assumption around the
/// flown touchdown, configs/viking.toml's [campaign]: the design report's
/// limits were not reachable), and the flown Viking Lander 1 touchdown.
const VIKING: &[Case] = &[
    Case {
        name: "3.6 m/s vertical, level ground",
        source: "viking.toml design box, 3 sigma",
        sets: &["touchdown.vertical_velocity_mps=3.6"],
    },
    Case {
        name: "3.6 m/s vertical with 1.0 m/s drift toward a leg, level ground",
        source: "viking.toml design box, 3 sigma",
        sets: &[
            "touchdown.vertical_velocity_mps=3.6",
            "touchdown.horizontal_velocity_mps=1.0",
            "touchdown.velocity_azimuth_deg=0",
        ],
    },
    Case {
        name: "3.6 m/s vertical with 1.0 m/s drift between legs, level ground",
        source: "viking.toml design box, 3 sigma",
        sets: &[
            "touchdown.vertical_velocity_mps=3.6",
            "touchdown.horizontal_velocity_mps=1.0",
            "touchdown.velocity_azimuth_deg=60",
        ],
    },
    Case {
        name: "2.4 m/s with 1.0 m/s drifting downhill on 19 deg, leg downhill, friction 0.8",
        source: "viking.toml design box, 3 sigma slope and drift",
        sets: &[
            "touchdown.horizontal_velocity_mps=1.0",
            "terrain.slope_deg=19",
            "terrain.downhill_azimuth_deg=0",
            "touchdown.velocity_azimuth_deg=0",
            "soil.friction_coefficient=0.8",
        ],
    },
    Case {
        name: "3.6 m/s vertical on 19 deg, leg downhill, friction 0.8",
        source: "viking.toml design box, 3 sigma",
        sets: &[
            "touchdown.vertical_velocity_mps=3.6",
            "terrain.slope_deg=19",
            "terrain.downhill_azimuth_deg=0",
            "soil.friction_coefficient=0.8",
        ],
    },
    Case {
        name: "Viking Lander 1 as flown: 2.30 m/s, drift under footpad 2, rocky soil under footpad 3",
        source: "Moore et al. 1977 (touchdown), 1987 (soils), as tests/soil.rs",
        sets: &[
            "touchdown.vertical_velocity_mps=2.30",
            "soil.overrides=[\
             {pads=[1], friction_angle_deg=18, cohesion_pa=1600, density_kg_m3=1150, relative_density=0.2},\
             {pads=[2], friction_angle_deg=30.8, cohesion_pa=1100, density_kg_m3=1400}]",
        ],
    },
];

/// Surveyor's corners of its design box (an assumption around the vernier
/// cutoff, configs/surveyor.toml's [campaign]), and Surveyor 5 as flown:
/// on a crater wall of about 20 deg, where it slid and stood (NASA APOD
/// 1996-10-20).
const SURVEYOR: &[Case] = &[
    Case {
        name: "4.6 m/s vertical, level ground",
        source: "surveyor.toml design box, 3 sigma",
        sets: &["touchdown.vertical_velocity_mps=4.6"],
    },
    Case {
        name: "4.6 m/s vertical with 0.9 m/s drift toward a leg, level ground",
        source: "surveyor.toml design box, 3 sigma",
        sets: &[
            "touchdown.vertical_velocity_mps=4.6",
            "touchdown.horizontal_velocity_mps=0.9",
            "touchdown.velocity_azimuth_deg=0",
        ],
    },
    Case {
        name: "4.6 m/s vertical with 0.9 m/s drift between legs, level ground",
        source: "surveyor.toml design box, 3 sigma",
        sets: &[
            "touchdown.vertical_velocity_mps=4.6",
            "touchdown.horizontal_velocity_mps=0.9",
            "touchdown.velocity_azimuth_deg=60",
        ],
    },
    Case {
        name:
            "3.6 m/s with 0.9 m/s drifting downhill on 15 deg, between legs downhill, friction 1.0",
        source: "surveyor.toml design box, 3 sigma slope and drift",
        sets: &[
            "touchdown.horizontal_velocity_mps=0.9",
            "terrain.slope_deg=15",
            "terrain.downhill_azimuth_deg=60",
            "touchdown.velocity_azimuth_deg=60",
            "soil.friction_coefficient=1.0",
        ],
    },
    Case {
        name: "Surveyor 5 as flown: onto a crater wall of about 20 deg (it slid and stood)",
        source: "NASA APOD 1996-10-20 (Surveyor project picture); nominal velocity and friction",
        sets: &["terrain.slope_deg=20"],
    },
];

/// Where the Apollo LM model does not meet its design envelope.
const APOLLO_LM_DEVIATIONS: &[Deviation] = &[
    Deviation {
        case: Case {
            name: "7-4 drifting uphill on 12 deg onto the uphill leg, pads locked",
            source: "TN D-6850 Fig. 10 and p. 3",
            sets: &[
                "touchdown.vertical_velocity_mps=2.13",
                "touchdown.horizontal_velocity_mps=1.22",
                "terrain.slope_deg=12",
                "terrain.downhill_azimuth_deg=45",
                "touchdown.velocity_azimuth_deg=225",
                "soil.friction_coefficient=1.0",
            ],
        },
        outcome: Outcome::StrokeExceedance,
        reason: "held level to the local vertical on 12 deg, the uphill pad meets the ground \
             4.24 m x tan 12 deg = 0.90 m before the cross pads, more than the 0.81 m \
             primary stroke: the uphill leg alone takes the impact until the body has \
             pitched onto the others, and with the assumed inertia (28,000 kg m^2) and \
             assumed crush loads it bottoms (100.1 % of its stroke; raising the second \
             stage to 28 kN still bottoms it, so the loads are not the cause). The flown \
             LM's inertia, strut angles and crush loads (not reachable here) decide it",
    },
    Deviation {
        case: CASE_PROTUBERANCE,
        outcome: Outcome::StrokeExceedance,
        reason: "the same mechanism: the protuberance lifts the uphill pad 0.46 m above a \
                 6 deg slope, 0.90 m above the cross pads in all, and that leg bottoms \
                 (100.0 %) before the body has pitched onto the others",
    },
];

const CASE_PROTUBERANCE: Case = Case {
        name: "7-4 downhill on a 6 deg mean slope, a protuberance under the uphill pad (12 deg effective)",
        source: "TN D-6850 p. 3 (effective slope includes protuberances); height 0.46 m as the depression, diameter 1.2 m an assumption",
        sets: &[
            "touchdown.vertical_velocity_mps=2.13",
            "touchdown.horizontal_velocity_mps=1.22",
            "terrain.slope_deg=6",
            "terrain.downhill_azimuth_deg=45",
            "touchdown.velocity_azimuth_deg=45",
            "soil.friction_coefficient=1.0",
            "terrain.features=[{kind=\"rock\", under_leg=2, diameter_m=1.2, height_m=0.46}]",
        ],
    };

fn run(lander: &str, case: &Case) -> LandingResult {
    let mut sets: Vec<&str> = case.sets.to_vec();
    sets.push("simulation.max_time_s=8");
    simulate(&common::model(lander, &sets), None)
}

fn describe(r: &LandingResult) -> String {
    format!(
        "{}{} (margins {:?}, max stroke fraction {:.3})",
        r.outcome.name(),
        r.failure_stage
            .map(|s| format!(" at {s}"))
            .unwrap_or_default(),
        r.margins.0 .0,
        r.max_stroke_fraction
    )
}

/// Each case is stable with every margin positive; every failure is named
/// with its source before the test fails.
fn design_cases_hold(lander: &str, cases: &[Case]) {
    let mut failed = Vec::new();
    for c in cases {
        let r = run(lander, c);
        let positive = r.margins.0 .0.iter().flatten().all(|m| *m > 0.0);
        eprintln!("{lander}: {}: {}", c.name, describe(&r));
        if r.outcome != Outcome::Stable || !positive {
            failed.push(format!("{} [{}]: {}", c.name, c.source, describe(&r)));
        }
    }
    assert!(failed.is_empty(), "{lander}: {failed:#?}");
}

fn deviations_still_deviate(lander: &str, deviations: &[Deviation]) {
    for d in deviations {
        let r = run(lander, &d.case);
        assert_eq!(
            r.outcome,
            d.outcome,
            "{lander}: {} no longer deviates as recorded ({}); reason recorded: {}. \
             Move it to the design cases if it now passes.",
            d.case.name,
            describe(&r),
            d.reason
        );
    }
}

#[test]
fn apollo_lm_design_cases_are_stable_with_positive_margins() {
    design_cases_hold("apollo-lm", APOLLO_LM);
}

#[test]
fn viking_design_cases_are_stable_with_positive_margins() {
    design_cases_hold("viking", VIKING);
}

#[test]
fn surveyor_design_cases_are_stable_with_positive_margins() {
    design_cases_hold("surveyor", SURVEYOR);
}

#[test]
fn apollo_lm_known_deviations_still_deviate() {
    deviations_still_deviate("apollo-lm", APOLLO_LM_DEVIATIONS);
}

/// Every shipped lander config (gear-only files aside) passes `check`'s
/// validation, including its study sections, and its nominal landing
/// settles with an energy balance within 0.5 %.
#[test]
fn every_shipped_lander_checks_and_its_nominal_landing_settles() {
    // Every file in configs/ (the `*-beyond` files and mars.toml through
    // their `extends`) validates as `check` does.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let doc = envelope::config::Document::load(&path).unwrap();
            envelope::envelope::validate::document(&doc, &Default::default())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            seen += 1;
        }
    }
    assert!(seen >= 9, "{seen} configs");
    for name in common::LANDERS {
        let mut doc = envelope::config::Document::load(&common::config_path(name)).unwrap();
        doc.apply_sets(&[]).unwrap();
        envelope::envelope::validate::document(&doc, &Default::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let r = simulate(&common::model(name, &[]), None);
        assert!(r.settled, "{name}: nominal landing {}", describe(&r));
        assert_eq!(r.outcome, Outcome::Stable, "{name}: {}", describe(&r));
        assert!(
            r.energy_error_fraction < 0.005,
            "{name}: energy error {}",
            r.energy_error_fraction
        );
    }
}

/// `check` prints the touchdown energy at the design limits (the
/// dispersions' upper limits: a truncated normal's bound) against the
/// capacities: `½ m (v_v² + v_h²) + m g s cos θ` by hand for the LM.
#[test]
fn check_prints_the_design_energy_against_the_capacities() {
    let out = common::envelope_bin()
        .args(["check", "--json", "--config"])
        .arg(common::config_path("apollo-lm"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let d = &v["design"];
    assert_eq!(d["limits_from"], "dispersions");
    assert_eq!(d["vertical_velocity_mps"], 3.05);
    assert_eq!(d["horizontal_velocity_mps"], 1.22);
    let m = v["total_mass_kg"].as_f64().unwrap();
    let ke = 0.5 * m * (3.05f64.powi(2) + 1.22f64.powi(2));
    assert!((d["kinetic_energy_j"].as_f64().unwrap() - ke).abs() < 1e-6 * ke);
    // The primary strut from its upper attach (2.2, 0, 1.8) to the pad
    // (4.24, 0, -1.4) in leg axes, 0.81 m of stroke.
    let (dx, dz) = (4.24f64 - 2.2, -1.4f64 - 1.8);
    let drop = 0.81 * dz.abs() / (dx * dx + dz * dz).sqrt();
    let pe = m * 1.62 * drop;
    assert!((d["stroke_potential_energy_j"].as_f64().unwrap() - pe).abs() < 1e-6 * pe);
    let e = ke + pe;
    // Two stages: 12 kN over 0.25 m, 20 kN over the next 0.56 m.
    let main = 12000.0 * 0.25 + 20000.0 * 0.56;
    assert!((d["main_strut_ratio"].as_f64().unwrap() - main / e).abs() < 1e-6);
    let text = common::envelope_bin()
        .args(["check", "--config"])
        .arg(common::config_path("apollo-lm"))
        .output()
        .unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("design energy"), "{text}");
    assert!(
        text.contains("one leg cannot take a leg-first landing"),
        "{text}"
    );
}

/// Configs are engineering documents: every number of a lander section
/// (everything but the study's `[campaign]`, `[dispersions]`,
/// `[[envelope]]`, `[[boundary]]`, `[requirements]` and `[gear_analysis]`)
/// carries a comment on its line naming its source or its assumption.
#[test]
fn every_lander_number_in_configs_carries_its_source() {
    const STUDY: [&str; 6] = [
        "campaign",
        "dispersions",
        "envelope",
        "boundary",
        "requirements",
        "gear_analysis",
    ];
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut bare = Vec::new();
    let mut numbers = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let mut section = String::new();
        for (i, line) in std::fs::read_to_string(&path).unwrap().lines().enumerate() {
            let (code, comment) = line.split_once('#').unwrap_or((line, ""));
            let trimmed = code.trim_start();
            if trimmed.starts_with('[') && !trimmed.starts_with("[0") {
                section = trimmed
                    .trim_start_matches('[')
                    .split(['.', ']'])
                    .next()
                    .unwrap_or("")
                    .trim_matches('"')
                    .to_string();
            }
            if STUDY.contains(&section.as_str()) {
                continue;
            }
            let value = code.split_once('=').map_or(code, |(_, v)| v);
            let has_number = value
                .trim_start_matches([' ', '[', '{'])
                .starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '+');
            if has_number {
                numbers += 1;
                if comment.trim().is_empty() {
                    bare.push(format!("{}:{}: {line}", path.display(), i + 1));
                }
            }
        }
    }
    assert!(numbers > 150, "{numbers} numbers read");
    assert!(
        bare.is_empty(),
        "numbers without a source:\n{}",
        bare.join("\n")
    );
}
