//! `envelope check`: derived quantities of a validated model.

use serde::Serialize;

use crate::config::model::Model;
use crate::physics::body::composite;
use crate::physics::stability::static_tip_angle;

/// Static tip-over angle for one orientation.
#[derive(Debug, Clone, Serialize)]
pub struct TipAngle {
    /// The `terrain.downhill_azimuth_deg` that gives this orientation.
    pub downhill_azimuth_deg: f64,
    /// Geometric static tip angle atan(d/h), deg.
    pub angle_deg: f64,
    /// Distance from the c.g. axis to the footprint boundary downhill, m.
    pub pivot_distance_m: f64,
}

/// One strut's geometry and capacity.
#[derive(Debug, Clone, Serialize)]
pub struct StrutReport {
    /// Leg index.
    pub leg: usize,
    /// `main`, `drag_a` (+y side) or `drag_b`.
    pub strut: &'static str,
    /// Unstroked length, m.
    pub length_m: f64,
    /// Available compression stroke, m.
    pub stroke_compression_m: f64,
    /// Available extension stroke, m.
    pub stroke_extension_m: f64,
    /// Crush energy capacity in compression, J.
    pub crush_capacity_compression_j: f64,
    /// Crush energy capacity in tension, J.
    pub crush_capacity_tension_j: f64,
}

/// The `check` report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Config name.
    pub name: String,
    /// Body plus footpads, kg.
    pub total_mass_kg: f64,
    /// Center body alone, kg.
    pub body_mass_kg: f64,
    /// C.g. height above the footpad plane (gear unstroked), m.
    pub cg_height_m: f64,
    /// Mean footpad distance from the body axis, m.
    pub footprint_radius_m: f64,
    /// Orientation name ⇒ static tip angle.
    pub static_tip_angle_deg: std::collections::BTreeMap<String, TipAngle>,
    /// Every strut.
    pub struts: Vec<StrutReport>,
    /// Sum of all compression crush capacities, J.
    pub gear_crush_capacity_j: f64,
    /// Touchdown kinetic energy of the configured case, J.
    pub touchdown_kinetic_energy_j: f64,
    /// Footpad honeycomb crush capacity per pad, J (0 without one).
    pub footpad_crush_capacity_j: f64,
    /// Modal frequencies of the flexible body, Hz (empty: rigid).
    pub mode_frequencies_hz: Vec<f64>,
    /// Output point names.
    pub output_points: Vec<String>,
    /// The configured step, s.
    pub dt_s: f64,
    /// The explicit-stability limit of the step, s.
    pub step_limit_s: f64,
    /// The config key of the element that sets it.
    pub step_limit_element: String,
    /// Energy to tip the lander over its nearest edge from rest on level
    /// ground, J (the tip-over margin's scale).
    pub tip_reference_energy_j: f64,
    /// Body clearance at rest on level ground, m (the body-contact
    /// margin's scale).
    pub rest_clearance_m: Option<f64>,
    /// The touchdown energy at the design limits, and each capacity
    /// against it.
    pub design: DesignEnergy,
}

/// The energy the gear must absorb at the design limits of the touchdown:
/// `E = ½ m (v_v² + v_h²) + m g s_v`, with `v_v`, `v_h` the largest
/// vertical and horizontal velocities of the campaign's box (a dispersion's
/// upper bound, or its 3-sigma value when unbounded; the configured value
/// when not dispersed) and `s_v` the c.g. drop when a main strut strokes
/// fully along its own line (stroke times the cosine of its angle to the
/// body axis). A landing that strikes one leg first puts most of `E`
/// through that leg, so the capacity of one leg is the number to compare;
/// the whole gear's is the most it can ever take.
#[derive(Debug, Clone, Serialize)]
pub struct DesignEnergy {
    /// Where the limits come from: `dispersions` or `configured case`.
    pub limits_from: String,
    /// Largest vertical touchdown velocity, m/s.
    pub vertical_velocity_mps: f64,
    /// Largest horizontal touchdown velocity, m/s.
    pub horizontal_velocity_mps: f64,
    /// Kinetic energy at those limits, J.
    pub kinetic_energy_j: f64,
    /// Potential energy released through the main strut's stroke, J.
    pub stroke_potential_energy_j: f64,
    /// Their sum, `E`, J.
    pub touchdown_energy_j: f64,
    /// Compression capacity of one main strut over `E`.
    pub main_strut_ratio: f64,
    /// Compression capacity of one leg (all its struts and its footpad's
    /// crushable base) over `E` (the least over the legs).
    pub leg_ratio: f64,
    /// Compression capacity of the whole gear over `E`.
    pub gear_ratio: f64,
    /// A strut absorbs energy through a rate term (viscous or orifice
    /// damping) that the crush capacities leave out.
    pub rate_dependent: bool,
}

impl Report {
    /// Set the design limits from the campaign's dispersions (the
    /// configured touchdown when none disperses a velocity).
    pub fn with_design_limits(
        mut self,
        model: &Model,
        dims: &[super::dispersion::Dispersion],
    ) -> Report {
        let td = &model.touchdown;
        let limit = |key: &str, configured: f64| {
            dims.iter().find(|d| d.key == key).map(|d| {
                let v = d.upper_limit();
                if d.relative {
                    v * configured
                } else {
                    v
                }
            })
        };
        let vv = limit("touchdown.vertical_velocity_mps", td.vertical_velocity_mps);
        let vh = limit(
            "touchdown.horizontal_velocity_mps",
            td.horizontal_velocity_mps,
        );
        let from = if vv.is_some() || vh.is_some() {
            "dispersions"
        } else {
            "configured case"
        };
        self.design = design_energy(
            model,
            from,
            vv.unwrap_or(td.vertical_velocity_mps),
            vh.unwrap_or(td.horizontal_velocity_mps),
        );
        self
    }
}

fn design_energy(model: &Model, from: &str, vv: f64, vh: f64) -> DesignEnergy {
    let l = &model.lander;
    let pads: Vec<_> = l.legs.iter().map(|g| g.pad_m).collect();
    let mass = composite(l, pads.iter()).mass_kg;
    let kinetic = 0.5 * mass * (vv * vv + vh * vh);
    let drop = l
        .legs
        .iter()
        .map(|leg| {
            let axis = leg.pad_m - leg.main_upper_m;
            leg.struts[0].stroke_compression_m * axis.z.abs() / axis.norm()
        })
        .fold(0.0, f64::max);
    let potential = mass * model.gravity_mps2 * drop;
    let energy = kinetic + potential;
    let pad = l
        .pad_crush
        .as_ref()
        .map_or(0.0, |c| c.compression_capacity_j());
    let leg_capacity = |leg: &crate::physics::lander::Leg| {
        pad + leg
            .struts
            .iter()
            .map(|s| s.compression_capacity_j())
            .sum::<f64>()
    };
    let main = l
        .legs
        .iter()
        .map(|g| g.struts[0].compression_capacity_j())
        .fold(f64::INFINITY, f64::min);
    let leg = l
        .legs
        .iter()
        .map(leg_capacity)
        .fold(f64::INFINITY, f64::min);
    let gear: f64 = l.legs.iter().map(leg_capacity).sum();
    let rate_dependent = l
        .legs
        .iter()
        .any(|g| g.struts.iter().any(|s| s.rate_load(1.0) != 0.0));
    DesignEnergy {
        rate_dependent,
        limits_from: from.to_owned(),
        vertical_velocity_mps: vv,
        horizontal_velocity_mps: vh,
        kinetic_energy_j: kinetic,
        stroke_potential_energy_j: potential,
        touchdown_energy_j: energy,
        main_strut_ratio: main / energy,
        leg_ratio: leg / energy,
        gear_ratio: gear / energy,
    }
}

/// Derive the report.
pub fn report(model: &Model) -> Report {
    let l = &model.lander;
    let pads: Vec<_> = l.legs.iter().map(|g| g.pad_m).collect();
    let props = composite(l, pads.iter());
    let plane_z = pads.iter().map(|p| p.z).sum::<f64>() / pads.len() as f64;
    let radius = pads
        .iter()
        .map(|p| (p.x * p.x + p.y * p.y).sqrt())
        .sum::<f64>()
        / pads.len() as f64;
    let mut tips = std::collections::BTreeMap::new();
    let a0 = l.legs[0].azimuth_rad;
    let a1 = l.legs[1].azimuth_rad;
    for (name, az) in [
        ("leg_downhill", a0),
        ("between_legs_downhill", 0.5 * (a0 + a1)),
    ] {
        if let Some(angle) = static_tip_angle(&pads, &props.cg_m, az) {
            let h = props.cg_m.z - plane_z;
            tips.insert(
                name.to_string(),
                TipAngle {
                    downhill_azimuth_deg: (az.to_degrees() * 1e9).round() / 1e9,
                    angle_deg: angle.to_degrees(),
                    pivot_distance_m: h * angle.tan(),
                },
            );
        }
    }
    let names = crate::physics::lander::STRUT_NAMES;
    let mut struts = Vec::new();
    let mut capacity = 0.0;
    for (i, leg) in l.legs.iter().enumerate() {
        for (j, s) in leg.struts.iter().enumerate() {
            capacity += s.compression_capacity_j();
            struts.push(StrutReport {
                leg: i,
                strut: names[j],
                length_m: leg.lengths_m[j],
                stroke_compression_m: s.stroke_compression_m,
                stroke_extension_m: s.stroke_extension_m,
                crush_capacity_compression_j: s.compression_capacity_j(),
                crush_capacity_tension_j: s.tension_capacity_j(),
            });
        }
    }
    let limit = crate::physics::step_limit::explicit_limit(l);
    let td = &model.touchdown;
    let v2 = td.vertical_velocity_mps.powi(2) + td.horizontal_velocity_mps.powi(2);
    Report {
        name: model.name.clone(),
        total_mass_kg: props.mass_kg,
        body_mass_kg: l.body_mass_kg,
        cg_height_m: props.cg_m.z - plane_z,
        footprint_radius_m: radius,
        static_tip_angle_deg: tips,
        struts,
        gear_crush_capacity_j: capacity,
        touchdown_kinetic_energy_j: 0.5 * props.mass_kg * v2,
        footpad_crush_capacity_j: l
            .pad_crush
            .as_ref()
            .map_or(0.0, |c| c.compression_capacity_j()),
        mode_frequencies_hz: l.flexible.as_ref().map_or(Vec::new(), |f| {
            f.modes
                .iter()
                .map(|m| m.omega_radps / (2.0 * std::f64::consts::PI))
                .collect()
        }),
        output_points: l.output_points.iter().map(|p| p.name.clone()).collect(),
        dt_s: model.sim.dt_s,
        step_limit_s: limit.dt_max_s,
        step_limit_element: format!("{} at leg {}", limit.dominant_key, limit.leg),
        tip_reference_energy_j: l.tip_reference_energy_j,
        rest_clearance_m: l.rest_clearance_m,
        design: design_energy(
            model,
            "configured case",
            td.vertical_velocity_mps,
            td.horizontal_velocity_mps,
        ),
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{}: config is valid", self.name)?;
        writeln!(
            f,
            "  total mass        {:10.2} kg (body {:.2} kg)",
            self.total_mass_kg, self.body_mass_kg
        )?;
        writeln!(
            f,
            "  c.g. height       {:10.3} m above the footpad plane",
            self.cg_height_m
        )?;
        writeln!(f, "  footprint radius  {:10.3} m", self.footprint_radius_m)?;
        for (name, t) in &self.static_tip_angle_deg {
            writeln!(
                f,
                "  static tip angle  {:10.2} deg  {name} (terrain.downhill_azimuth_deg = {:.1})",
                t.angle_deg, t.downhill_azimuth_deg
            )?;
        }
        writeln!(
            f,
            "  touchdown KE      {:10.1} J, gear crush capacity {:.1} J",
            self.touchdown_kinetic_energy_j, self.gear_crush_capacity_j
        )?;
        writeln!(
            f,
            "  tip reference     {:10.1} J to tip over the nearest edge from rest",
            self.tip_reference_energy_j
        )?;
        write!(f, "{}", self.design)?;
        if let Some(c) = self.rest_clearance_m {
            writeln!(f, "  body clearance    {c:10.3} m at rest on level ground")?;
        }
        writeln!(
            f,
            "  step              {:10.2e} s, explicit-stability limit {:.2e} s ({})",
            self.dt_s, self.step_limit_s, self.step_limit_element
        )?;
        if self.footpad_crush_capacity_j > 0.0 {
            writeln!(
                f,
                "  footpad crush     {:10.1} J capacity per pad",
                self.footpad_crush_capacity_j
            )?;
        }
        if !self.mode_frequencies_hz.is_empty() {
            let list: Vec<String> = self
                .mode_frequencies_hz
                .iter()
                .map(|h| format!("{h:.1}"))
                .collect();
            writeln!(f, "  flexible body     {} Hz modes", list.join(", "))?;
        }
        if !self.output_points.is_empty() {
            writeln!(f, "  output points     {}", self.output_points.join(", "))?;
        }
        writeln!(
            f,
            "  struts: leg strut   length_m  stroke_c_m  stroke_e_m  capacity_c_j  capacity_t_j"
        )?;
        for s in &self.struts {
            writeln!(
                f,
                "          {:3} {:6} {:9.3} {:11.3} {:11.3} {:13.1} {:13.1}",
                s.leg,
                s.strut,
                s.length_m,
                s.stroke_compression_m,
                s.stroke_extension_m,
                s.crush_capacity_compression_j,
                s.crush_capacity_tension_j
            )?;
        }
        Ok(())
    }
}

impl std::fmt::Display for DesignEnergy {
    /// The design limits' energy against the gear's capacity.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let d = self;
        writeln!(
            f,
            "  design limits     {:10.2} m/s vertical, {:.2} m/s horizontal (from the {})",
            d.vertical_velocity_mps, d.horizontal_velocity_mps, d.limits_from
        )?;
        writeln!(
            f,
            "  design energy     {:10.1} J = KE {:.1} J + m g s through a main strut's stroke {:.1} J",
            d.touchdown_energy_j, d.kinetic_energy_j, d.stroke_potential_energy_j
        )?;
        writeln!(
            f,
            "  capacity/energy   {:10.2} one main strut, {:.2} one leg, {:.2} the gear{}",
            d.main_strut_ratio,
            d.leg_ratio,
            d.gear_ratio,
            if d.leg_ratio < 1.0 && !d.rate_dependent {
                " (one leg cannot take a leg-first landing at the limits)"
            } else {
                ""
            }
        )?;
        if d.rate_dependent {
            writeln!(
                f,
                "                    (crush capacities only: a damper's work depends on its stroke rate and is not in them)"
            )?;
        }
        Ok(())
    }
}
