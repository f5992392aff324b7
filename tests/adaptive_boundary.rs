//! Adaptive boundaries (`[[boundary]] method = "adaptive"`) on the planar
//! rigid-pivot tip-over case, whose boundary is known in closed form.

mod common;

use envelope::config::Document;
use envelope::envelope::boundary::{self, Point};

const SLOPES: [f64; 5] = [4.0, 7.0, 10.0, 13.0, 16.0];
const VV: f64 = 0.6;

/// The rigid-pivot lander with an adaptive boundary of critical horizontal
/// velocity against slope, over `[0, y_max]`.
fn adaptive_doc(tolerance: f64, extra: &str) -> (Document, f64) {
    let mut doc = Document::load(&common::config_path("mars")).unwrap();
    doc.apply_sets(&common::rigid_pivot_sets(SLOPES[0], VV))
        .unwrap();
    let model = envelope::build_model(&doc).unwrap();
    let top = SLOPES
        .iter()
        .map(|t| common::planar_critical_velocity(&model, *t, VV))
        .fold(0.0, f64::max);
    let y_max = 1.5 * top;
    let table: toml::Table = format!(
        "[[boundary]]\nmethod = \"adaptive\"\nx = \"terrain.slope_deg\"\nx_values = {SLOPES:?}\n\
         y = \"touchdown.horizontal_velocity_mps\"\ny_min = 0.0\ny_max = {y_max}\n\
         tolerance = {tolerance}\ncriterion = \"tip_over\"\n{extra}"
    )
    .parse()
    .unwrap();
    doc.table
        .insert("boundary".into(), table["boundary"].clone());
    (doc, y_max)
}

fn run(doc: &Document, threads: usize) -> Vec<Point> {
    let sweeps = boundary::sweeps(&envelope::config::plan::StudyPlan::new(doc).unwrap()).unwrap();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| sweeps[0].run().unwrap())
}

/// The mean distance, as a fraction of the y range, of a contour to the
/// planar criterion at the slopes.
fn mean_distance(doc: &Document, ys: &[f64], y_max: f64) -> f64 {
    let model = envelope::build_model(doc).unwrap();
    SLOPES
        .iter()
        .zip(ys)
        .map(|(t, y)| (y - common::planar_critical_velocity(&model, *t, VV)).abs() / y_max)
        .sum::<f64>()
        / ys.len() as f64
}

/// The landings a full-factorial `n × n` grid over slope 4-16 deg and
/// `[0, y_max]` needs to come as close to the closed-form boundary as `d`:
/// its contour is the midpoint between the last safe and first failing
/// grid value per grid slope, interpolated to the slopes, judged by the
/// closed form itself (the best a grid can do: a simulated grid adds the
/// simulator's own departure from the planar criterion).
fn grid_landings_to_reach(doc: &Document, y_max: f64, d: f64) -> usize {
    let model = envelope::build_model(doc).unwrap();
    let critical = |t: f64| common::planar_critical_velocity(&model, t, VV);
    let (t0, t1) = (SLOPES[0], SLOPES[SLOPES.len() - 1]);
    for n in 2..400usize {
        let g = |k: usize| k as f64 / (n - 1) as f64;
        let column: Vec<f64> = (0..n)
            .map(|i| {
                let c = critical(t0 + g(i) * (t1 - t0)) / y_max;
                match (0..n).position(|k| g(k) > c) {
                    None => 1.0,
                    Some(0) => 0.0,
                    Some(k) => 0.5 * (g(k - 1) + g(k)),
                }
            })
            .collect();
        let ys: Vec<f64> = SLOPES
            .iter()
            .map(|t| {
                let u = (t - t0) / (t1 - t0) * (n - 1) as f64;
                let i = (u.floor() as usize).min(n - 2);
                let f = u - i as f64;
                y_max * (column[i] + f * (column[i + 1] - column[i]))
            })
            .collect();
        if mean_distance(doc, &ys, y_max) <= d {
            return n * n;
        }
    }
    panic!("no grid reaches {d}");
}

/// The adaptive contour of the rigid-pivot tip-over boundary lies within
/// the tolerance of the planar criterion on average, its band holds the
/// simulator's own boundary (a fine direct sweep), and it takes at most a
/// third of the landings of a grid as close; the same rows on 1 and 2
/// threads.
#[test]
fn adaptive_contour_finds_the_rigid_pivot_boundary_with_a_third_of_a_grid() {
    let tolerance = 0.02;
    let (doc, y_max) = adaptive_doc(tolerance, "budget = 150");
    let points = run(&doc, 2);
    let landings: u64 = points.iter().map(|p| p.landings).sum();
    let model = envelope::build_model(&doc).unwrap();
    // The simulator's own boundary: the direct sweep bisected to 0.1 %.
    let (mut fine, _) = adaptive_doc(0.001, "");
    fine.table["boundary"].as_array_mut().unwrap()[0]
        .as_table_mut()
        .unwrap()
        .insert("method".into(), "sweep".into());
    let sweep = run(&fine, 2);
    for (p, s) in points.iter().zip(&sweep) {
        println!(
            "slope {:>4}: adaptive {:.4} band {:.4}..{:.4}, sweep {:.4}, planar {:.4}, {} landings",
            p.x_value,
            p.y_critical,
            p.y_safe,
            p.y_fail,
            s.y_critical,
            common::planar_critical_velocity(&model, p.x_value, VV),
            p.landings
        );
        assert_eq!(p.method, "adaptive");
        assert!(
            !p.non_monotonic && !p.fails_at_min && !p.safe_at_max,
            "{p:?}"
        );
        assert!(p.y_fail - p.y_safe <= tolerance * y_max, "band {p:?}");
        assert!(
            p.y_safe <= s.y_critical && s.y_critical <= p.y_fail,
            "the band {}..{} misses the simulator's boundary {}",
            p.y_safe,
            p.y_fail,
            s.y_critical
        );
    }
    let ys: Vec<f64> = points.iter().map(|p| p.y_critical).collect();
    let d = mean_distance(&doc, &ys, y_max);
    let grid = grid_landings_to_reach(&doc, y_max, d);
    println!("{landings} landings, mean distance {d:.4} of the range; a grid needs {grid}");
    assert!(d <= tolerance, "mean distance {d}");
    assert!(
        3 * landings as usize <= grid,
        "{landings} landings, grid {grid}"
    );
    assert!(landings <= 150);
    let one = run(&doc, 1);
    assert_eq!(format!("{one:?}"), format!("{points:?}"));
}

/// Keys of the other method, and impossible settings, are refused by name.
#[test]
fn adaptive_settings_errors_name_the_key() {
    for (extra, key) in [
        ("scan_points = 4", "boundary.0.scan_points"),
        ("budget = 8", "boundary.0.budget"),
        ("levels = [1.5]", "boundary.0.levels"),
        ("batch = 0", "boundary.0.batch"),
    ] {
        let (doc, _) = adaptive_doc(0.02, extra);
        let Err(e) = boundary::sweeps(&envelope::config::plan::StudyPlan::new(&doc).unwrap())
        else {
            panic!("{extra} accepted")
        };
        assert_eq!(e.key, key, "{extra}: {e}");
    }
    let (mut doc, _) = adaptive_doc(0.02, "");
    doc.table["boundary"].as_array_mut().unwrap()[0]
        .as_table_mut()
        .unwrap()
        .insert("method".into(), "sweep".into());
    doc.table["boundary"].as_array_mut().unwrap()[0]
        .as_table_mut()
        .unwrap()
        .insert("budget".into(), 100.into());
    assert_eq!(
        boundary::sweeps(&envelope::config::plan::StudyPlan::new(&doc).unwrap())
            .err()
            .unwrap()
            .key,
        "boundary.0.budget"
    );
}

/// A campaign with an adaptive boundary on the inputs of a 2-D envelope:
/// `boundary.parquet` holds its rows, and the envelope's heat map and the
/// boundary's own figure draw it (the contour's green in the SVG).
#[test]
fn a_campaign_writes_and_draws_the_adaptive_contour() {
    let (mut doc, y_max) = adaptive_doc(0.05, "budget = 40");
    let extra: toml::Table = format!(
        "[campaign]\nsamples = 40\nseed = 3\n\
         [dispersions.\"terrain.slope_deg\"]\ndistribution = \"uniform\"\nmin = 4.0\nmax = 16.0\n\
         [dispersions.\"touchdown.horizontal_velocity_mps\"]\ndistribution = \"uniform\"\nmin = 0.0\nmax = {y_max}\n\
         [[envelope]]\nname = \"tip\"\nx = \"terrain.slope_deg\"\nx_bins = 2\n\
         y = \"touchdown.horizontal_velocity_mps\"\ny_bins = 2\ncriterion = \"tip_over\"\n"
    )
    .parse()
    .unwrap();
    for k in ["campaign", "dispersions", "envelope"] {
        doc.table.insert(k.into(), extra[k].clone());
    }
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("adaptive.toml");
    std::fs::write(&config, doc.to_toml()).unwrap();
    let out = dir.path().join("out");
    let run = common::envelope_bin()
        .arg("--config")
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.code().is_some_and(|c| c <= 1),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains("band"), "{stdout}");
    let rows = boundary::read(&out.join("boundary.parquet")).unwrap();
    let adaptive: Vec<&Point> = rows.iter().filter(|p| p.method == "adaptive").collect();
    assert_eq!(adaptive.len(), SLOPES.len());
    assert!(adaptive
        .iter()
        .all(|p| p.level == 0.5 && p.y_safe <= p.y_fail));
    let landings: u64 = adaptive.iter().map(|p| p.landings).sum();
    assert!((16..=40).contains(&landings), "{landings}");
    let green = "#008C3C";
    let heat = std::fs::read_to_string(out.join("envelope_tip.svg")).unwrap();
    assert!(heat.contains(green), "no adaptive contour on the heat map");
    let own = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .find(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.starts_with("boundary_") && n.ends_with(".svg")
        })
        .expect("the boundary's own figure");
    assert!(std::fs::metadata(own.path()).unwrap().len() > 0);
}

/// With the vertical velocity dispersed, `v ~ N(0.6, 0.15)` m/s truncated
/// to 0.1-1.1 m/s, each
/// landing is a draw: failure falls as `v` rises (the planar critical
/// horizontal velocity grows linearly with it), so `P(fail | θ, u) = P(v <
/// v*(θ, u))` and the contour of level `L` is the planar critical velocity
/// at `v`'s `L` quantile. The adaptive contours at 0.5 and 0.1 lie near
/// those, in order, and the design is the same on 1 and 2 threads.
#[test]
fn dispersed_others_give_the_contours_of_the_failure_probability() {
    let (std, budget) = (0.15, 160);
    let (mut doc, y_max) = adaptive_doc(
        0.02,
        &format!("budget = {budget}\nbatch = 8\nothers = \"dispersed\"\nlevels = [0.5, 0.1]"),
    );
    doc.table["terrain"].as_table_mut().unwrap().remove("rocks");
    let extra: toml::Table = format!(
        "[dispersions.\"touchdown.vertical_velocity_mps\"]\n\
         distribution = \"truncated_normal\"\nmean = {VV}\nstd = {std}\nmin = 0.1\nmax = 1.1\n"
    )
    .parse()
    .unwrap();
    doc.table
        .insert("dispersions".into(), extra["dispersions"].clone());
    let points = run(&doc, 2);
    let model = envelope::build_model(&doc).unwrap();
    let landings: u64 = points.iter().map(|p| p.landings).sum();
    assert_eq!(landings, budget);
    for level in [0.5, 0.1] {
        let v = envelope::campaign::dispersion::Dispersion::parse(
            "touchdown.vertical_velocity_mps",
            &doc.table["dispersions"]["touchdown.vertical_velocity_mps"],
        )
        .unwrap()
        .quantile(level);
        let at: Vec<&Point> = points.iter().filter(|p| p.level == level).collect();
        let d = at
            .iter()
            .map(|p| {
                let truth = common::planar_critical_velocity(&model, p.x_value, v);
                println!(
                    "P = {level}, slope {:>4}: adaptive {:.3} band {:.3}..{:.3}, planar at v = {v:.3}: {truth:.3}",
                    p.x_value, p.y_critical, p.y_safe, p.y_fail
                );
                (p.y_critical - truth).abs() / y_max
            })
            .sum::<f64>()
            / at.len() as f64;
        println!("P = {level}: mean distance {d:.4} of the range");
        assert!(d < 0.05, "P = {level}: mean distance {d}");
    }
    let lower = points.iter().filter(|p| p.level == 0.1);
    let upper = points.iter().filter(|p| p.level == 0.5);
    let ordered = lower
        .zip(upper)
        .filter(|(a, b)| a.y_critical < b.y_critical)
        .count();
    assert!(
        ordered >= 4,
        "P = 0.1 below P = 0.5 at {ordered} of 5 slopes"
    );
    let one = run(&doc, 1);
    assert_eq!(format!("{one:?}"), format!("{points:?}"));
}
