//! `envelope simulate`: one landing with time histories and plots.

use super::*;

pub fn cmd_simulate(
    c: &Common,
    compare_rigid: bool,
    replay: Option<(PathBuf, u64)>,
) -> anyhow::Result<i32> {
    let (config_text, model, dir) = landing_of(c, replay.as_ref())?;
    if c.dry_run {
        outln!(
            "{}: one landing into {} (dry run: nothing runs)",
            model.name,
            dir.display()
        );
        return Ok(0);
    }
    interrupt()?;
    let mut rec = Recorder::for_model(&model);
    let start = std::time::Instant::now();
    let result = simulate(&model, Some(&mut rec));
    let wall = start.elapsed().as_secs_f64();
    if result.interrupted {
        eprintln!(
            "envelope: interrupted at t = {:.3} s of the landing: nothing written",
            result.simulated_time_s
        );
        return Ok(130);
    }
    envelope::io::fs::create_dir_all(&dir)?;
    let mut json = result.to_json();
    if let serde_json::Value::Object(map) = &mut json {
        map.insert("config".into(), model.name.clone().into());
        map.insert("wall_time_s".into(), wall.into());
        map.insert("dt_s".into(), model.sim.dt_s.into());
        map.insert("rocks".into(), rocks_json(&model));
        map.insert("craters".into(), craters_json(&model));
    }
    let result_path = dir.join("result.json");
    envelope::io::fs::write(&result_path, serde_json::to_string_pretty(&json)?)?;
    let meta = envelope::io::parquet::metadata(&config_text, &[]);
    let ts_path = dir.join("timeseries.parquet");
    rec.write_parquet(&ts_path, &meta)?;
    let mut figures = plot::landing_figures(
        &dir,
        &model.name,
        &rec,
        model.lander.legs.len(),
        &rock_outlines(&model),
    )?;
    let mut rigid_summary = None;
    if compare_rigid {
        if model.lander.flexible.is_none() {
            anyhow::bail!(
                "--compare-rigid needs a flexible body: set body.flexible.enabled = true \
                 (e.g. configs/mars-flexible.toml)"
            );
        }
        let mut rigid_model = model.clone();
        rigid_model.lander.flexible = None;
        let mut rigid_rec = Recorder::for_model(&rigid_model);
        let rigid = simulate(&rigid_model, Some(&mut rigid_rec));
        if rigid.interrupted {
            eprintln!(
                "envelope: interrupted in the rigid comparison: the flexible landing is in {}",
                dir.display()
            );
            return Ok(130);
        }
        figures.extend(plot::compare_rigid(
            &dir,
            &model.name,
            &rec,
            &rigid_rec,
            &model.lander.output_points,
        )?);
        rigid_summary = Some(rigid);
    }
    print_result(&model, &result, rigid_summary.as_ref(), wall)?;
    outln!("  wrote    {}", result_path.display());
    outln!("           {}", ts_path.display());
    for f in figures {
        outln!("           {}", f.display());
    }
    Ok(0)
}

/// The landing's summary lines (and the rigid run's, with
/// `--compare-rigid`).
fn print_result(
    model: &envelope::Model,
    result: &envelope::landing::outcome::LandingResult,
    rigid: Option<&envelope::landing::outcome::LandingResult>,
    wall: f64,
) -> anyhow::Result<()> {
    outln!("{}: {}", model.name, result.outcome.name());
    if let Some(stage) = result.failure_stage {
        // The run ends at the step whose solve failed; an earlier
        // physical flag has its own time in the result.
        outln!(
            "  failed   in {} at {:.4} s: {}",
            stage.name(),
            result.simulated_time_s,
            stage.advice()
        );
    }
    outln!(
        "  margin   {:.3} m / {:.2} deg (least over the landing)",
        result.min_stability_margin_m,
        result.min_stability_margin_deg
    );
    outln!(
        "  peak g   {:.2} g at the c.g. (normal {:.2}, lateral {:.2})",
        result.peak_cg_accel_g,
        result.peak_normal_accel_g,
        result.peak_lateral_accel_g
    );
    for (p, k) in model.lander.output_points.iter().zip(&result.output_points) {
        outln!(
            "  {}  peak {:.2} g (normal {:.2}, lateral {:.2})",
            p.name,
            k.peak_accel_g,
            k.peak_normal_accel_g,
            k.peak_lateral_accel_g
        );
    }
    outln!(
        "  stroke   {:.1} % of available (max over struts)",
        100.0 * result.max_stroke_fraction
    );
    let margins: Vec<String> = Outcome::with_margins()
        .filter_map(|m| result.margins.0[m].map(|v| format!("{} {v:+.3}", m.name())))
        .collect();
    if !margins.is_empty() {
        outln!("  margins  {} (negative: failed)", margins.join(", "));
    }
    if let Some(r) = rigid {
        outln!(
            "  rigid    {}: peak g {:.2} at the c.g., stroke {:.1} %{}",
            r.outcome.name(),
            r.peak_cg_accel_g,
            100.0 * r.max_stroke_fraction,
            r.output_points
                .iter()
                .zip(&model.lander.output_points)
                .map(|(k, p)| format!(", {} {:.2} g", p.name, k.peak_accel_g))
                .collect::<String>()
        );
    }
    outln!(
        "  time     {:.3} s simulated in {} steps ({:.3} s wall){}",
        result.simulated_time_s,
        result.steps,
        wall,
        if result.settled {
            format!(", settled at {:.3} s", result.settle_time_s)
        } else {
            String::new()
        }
    );
    outln!(
        "  energy   balance error {:.3} %",
        100.0 * result.energy_error_fraction
    );
    Ok(())
}

/// The terrain's rocks for `result.json`: plane coordinates (downhill,
/// across), base diameter and height, m.
fn rocks_json(model: &envelope::Model) -> serde_json::Value {
    model
        .terrain
        .rocks
        .iter()
        .map(|r| {
            serde_json::json!({
                "xy_m": [r.xy_m.x, r.xy_m.y],
                "diameter_m": r.diameter_m,
                "height_m": r.height_m,
            })
        })
        .collect()
}

/// The terrain's craters for `result.json`: plane coordinates, rim-crest
/// diameter, depth below the crest and crest height, m.
fn craters_json(model: &envelope::Model) -> serde_json::Value {
    model
        .terrain
        .craters
        .iter()
        .map(|c| {
            serde_json::json!({
                "xy_m": [c.xy_m.x, c.xy_m.y],
                "diameter_m": c.diameter_m,
                "depth_m": c.depth_m,
                "rim_height_m": c.rim_height_m,
            })
        })
        .collect()
}

/// The rocks' bases and the craters' rim crests in plan view (world x, y).
fn rock_outlines(model: &envelope::Model) -> Vec<plot::RockOutline> {
    let (n, t1) = (model.terrain.normal(), model.terrain.downhill());
    let t2 = n.cross(&t1);
    model
        .terrain
        .rocks
        .iter()
        .map(|r| (r.xy_m, r.diameter_m))
        .chain(model.terrain.craters.iter().map(|c| (c.xy_m, c.diameter_m)))
        .map(|(xy, d)| {
            let c = t1 * xy.x + t2 * xy.y;
            plot::RockOutline {
                x: c.x,
                y: c.y,
                radius: 0.5 * d,
            }
        })
        .collect()
}

/// The landing to simulate: row `id` of `from` replayed (`--from`), or the
/// config's; its resolved config text, model and output folder.
fn landing_of(
    c: &Common,
    replay: Option<&(PathBuf, u64)>,
) -> anyhow::Result<(String, envelope::Model, PathBuf)> {
    Ok(match replay {
        Some((from, id)) => {
            if c.config.is_some() || !c.sets.is_empty() {
                anyhow::bail!(
                    "--from replays the row from the config in its runs.parquet: drop --config and --set"
                );
            }
            let r = envelope::campaign::replay::replay(from, *id)?;
            let (model, text) = (r.model, r.plan.text());
            let dir = c
                .out
                .clone()
                .unwrap_or_else(|| from.join("replay").join(id.to_string()));
            (text, model, dir)
        }
        None => {
            let (doc, model) = envelope::load_model(config_path(c)?, &c.sets)?;
            let dir = c.out.clone().unwrap_or_else(|| {
                PathBuf::from("envelopes")
                    .join(&model.name)
                    .join("simulate")
            });
            (doc.to_toml(), model, dir)
        }
    })
}
