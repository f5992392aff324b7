//! Time histories of one landing (`envelope simulate`): a column store
//! filled at a fixed interval, written as `timeseries.parquet`.

use std::path::Path;
use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;

use crate::io::parquet as parquet_io;
use crate::landing::{yaw_pitch_roll, LandingState, MonitorView, Observer, Workspace};
use crate::model::Model;
use crate::physics::lander::STRUT_NAMES as STRUTS;

/// Named `f64` columns with the unit of each in its name.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// Column names.
    pub names: Vec<String>,
    /// Column data.
    pub columns: Vec<Vec<f64>>,
    cursor: usize,
}

impl Observer for Recorder {
    fn sample(&mut self, model: &Model, s: &LandingState, ws: &Workspace, view: &MonitorView) {
        self.record(model, s, ws, view);
    }
}

impl Recorder {
    /// Columns for `model`, with room for the whole run.
    pub fn for_model(model: &Model) -> Recorder {
        let mut names: Vec<String> = [
            "time_s",
            "cg_x_m",
            "cg_y_m",
            "cg_z_m",
            "cg_vx_mps",
            "cg_vy_mps",
            "cg_vz_mps",
            "accel_normal_g",
            "accel_longitudinal_g",
            "accel_transverse_g",
            "yaw_deg",
            "pitch_deg",
            "roll_deg",
            "tilt_deg",
            "rate_roll_dps",
            "rate_pitch_dps",
            "rate_yaw_dps",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for i in 0..model.lander.legs.len() {
            for s in STRUTS {
                for q in ["stroke_m", "rate_mps", "load_n"] {
                    names.push(format!("leg{i}_{s}_{q}"));
                }
            }
            for q in [
                "x_m",
                "y_m",
                "z_m",
                "penetration_m",
                "soil_normal_n",
                "soil_tangential_n",
            ] {
                names.push(format!("pad{i}_{q}"));
            }
            names.push(format!("pad{i}_in_contact"));
        }
        for q in [
            "energy_kinetic_j",
            "energy_potential_j",
            "energy_strut_j",
            "energy_soil_j",
            "energy_friction_j",
            "energy_footpad_crush_j",
            "energy_damping_j",
            "energy_thrust_j",
            "energy_residual_j",
            "energy_elastic_j",
            "energy_modal_damping_j",
            "stability_margin_m",
            "stability_margin_deg",
            "body_clearance_m",
            "tip_potential_j",
            "tip_kinetic_j",
        ] {
            names.push(q.to_string());
        }
        for p in &model.lander.output_points {
            for q in [
                "accel_normal_g",
                "accel_longitudinal_g",
                "accel_transverse_g",
            ] {
                names.push(format!("{}_{q}", p.name));
            }
        }
        if let Some(f) = &model.lander.flexible {
            for i in 0..f.modes.len() {
                names.push(format!("mode{i}_q"));
                names.push(format!("mode{i}_qdot"));
            }
        }
        let rows = (model.sim.max_time_s / model.sim.record_interval_s).ceil() as usize + 2;
        let columns = names
            .iter()
            .map(|_| Vec::with_capacity(rows.min(1 << 20)))
            .collect();
        Recorder {
            names,
            columns,
            cursor: 0,
        }
    }

    fn push(&mut self, v: f64) {
        self.columns[self.cursor].push(v);
        self.cursor += 1;
    }

    /// Append one row.
    pub fn record(&mut self, model: &Model, s: &LandingState, ws: &Workspace, m: &MonitorView) {
        self.cursor = 0;
        self.push(s.t);
        for v in [s.pos.x, s.pos.y, s.pos.z, s.vel.x, s.vel.y, s.vel.z] {
            self.push(v);
        }
        self.push(m.accel_g.z);
        self.push(m.accel_g.x);
        self.push(m.accel_g.y);
        let [y, p, r] = yaw_pitch_roll(&s.q);
        self.push(y.to_degrees());
        self.push(p.to_degrees());
        self.push(r.to_degrees());
        let z = s.q * nalgebra::Vector3::z();
        self.push(z.z.clamp(-1.0, 1.0).acos().to_degrees());
        let w = ws.rot.transpose() * ws.omega;
        for v in [w.x, w.y, w.z] {
            self.push(v.to_degrees());
        }
        for i in 0..model.lander.legs.len() {
            let l = &ws.legs[i];
            for j in 0..3 {
                if l.active {
                    self.push(l.kin.stroke_m[j]);
                    self.push(l.kin.rate_mps[j]);
                    self.push(l.loads[j].total());
                } else {
                    self.push(f64::NAN);
                    self.push(0.0);
                    self.push(0.0);
                }
            }
            let p = ws.pad_point(i);
            for v in [p.x, p.y, p.z] {
                self.push(v);
            }
            let active = l.active;
            self.push(if active { l.penetration_m } else { f64::NAN });
            self.push(if active { l.soil_normal_n } else { 0.0 });
            self.push(if active {
                l.soil_tangential_n.norm()
            } else {
                0.0
            });
            self.push(if active && l.soil_normal_n > 0.0 {
                1.0
            } else {
                0.0
            });
        }
        let e = m.energy;
        for v in [
            e.kinetic_j,
            e.potential_j,
            e.strut_j,
            e.soil_j,
            e.friction_j,
            e.footpad_crush_j,
            e.damping_j,
            e.thrust_j,
            e.residual(m.initial_kinetic_j),
            e.elastic_j,
            e.modal_damping_j,
            m.margin_m,
            m.margin_rad.to_degrees(),
            m.clearance_m,
            m.potential_to_tip_j,
            m.tipping_kinetic_j,
        ] {
            self.push(v);
        }
        for a in &m.points_g[..model.lander.output_points.len()] {
            self.push(a.z);
            self.push(a.x);
            self.push(a.y);
        }
        if let Some(f) = &model.lander.flexible {
            for i in 0..f.modes.len() {
                self.push(s.modal_q[i]);
                self.push(s.modal_v[i]);
            }
        }
    }

    /// Column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// Write `timeseries.parquet`.
    pub fn write_parquet(&self, path: &Path, metadata: &[(String, String)]) -> crate::Result<()> {
        let fields: Vec<Field> = self
            .names
            .iter()
            .map(|n| parquet_io::with_unit(Field::new(n, DataType::Float64, false), n))
            .collect();
        let schema = Arc::new(Schema::new(fields));
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter()
            .map(|c| Arc::new(Float64Array::from(c.clone())) as ArrayRef)
            .collect();
        let batch = RecordBatch::try_new(schema.clone(), arrays)?;
        let mut w = parquet_io::Writer::create(path, schema, metadata, &[])?;
        w.write(&batch)?;
        w.finish()?;
        Ok(())
    }
}
