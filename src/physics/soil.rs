//! Footpad–soil interaction: a normal law per soil model (pressure–cutoff,
//! the paper's empirical bearing capacity, rigid) with crater memory,
//! Masing hysteresis, footprints and ploughing, and the stick-slip
//! tangential law shared by all of them. Penetration `d` (m) is along the
//! surface normal, positive into the soil; `r` (m/s) is its rate. The
//! formulas and their sources are in `docs/physics/soil.md`; the pad
//! shapes' bearing outline is in [`crate::physics::pad_shape`].

use nalgebra::Vector2;

/// Slack, m, when a depth is compared with the crater depth it was
/// computed from (round-off only).
const DEPTH_ROUND_OFF_M: f64 = 1e-12;

/// Normal law of one soil model (immutable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalLaw {
    /// Pressure rising linearly to a cutoff, plastic.
    PressureCutoff {
        /// Cutoff pressure, Pa.
        cutoff_pressure_pa: f64,
        /// Depth at which the cutoff is reached, m.
        cutoff_depth_m: f64,
    },
    /// Mobilised bearing capacity with rate and inertial terms, plastic.
    BearingCapacity {
        /// Effective friction angle after the local-shear reduction, rad.
        friction_angle_rad: f64,
        /// Bulk density, kg/m³.
        density_kg_m3: f64,
        /// Unit weight γ = ρ g_local, N/m³.
        unit_weight_n_m3: f64,
        /// Dynamic (velocity-squared) coefficient C_d.
        drag_coefficient: f64,
        /// Effective cohesion after the local-shear reduction, Pa.
        cohesion_pa: f64,
        /// Precomputed factors of the friction angle (no transcendental
        /// functions in the step).
        factors: BearingFactors,
        /// Settlement at which the bearing capacity is mobilised, s_f, m.
        failure_settlement_m: f64,
        /// Strain-rate coefficient K of `1 + K log₁₀(r/r₀)`.
        rate_coefficient: f64,
    },
    /// Rigid ground: a unilateral constraint, no penetration
    /// ([`crate::physics::footpad`]).
    Rigid,
}

/// Soil parameters of one contact (immutable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Soil {
    /// The normal law.
    pub normal: NormalLaw,
    /// Pad diameter B (the rim), m.
    pub pad_diameter_m: f64,
    /// The pad's underside.
    pub shape: PadShape,
    /// Slope of elastic unloading and reloading below the crater depth, N/m.
    pub unloading_stiffness_n_per_m: f64,
    /// Coulomb friction coefficient μ.
    pub friction_coefficient: f64,
    /// The pad's axis from the surface normal, rad: zero for a pad lying
    /// on the ground (a free joint), the excess over its joint's limit
    /// otherwise (set per step, [`Soil::tilted`]).
    pub tilt_rad: f64,
}

/// The underside of a footpad: axisymmetric. The penetration `d` is that of
/// its lowest point; the soil bears on the part of the pad below the
/// undisturbed surface. With its axis along the surface normal (the pads of
/// Viking, the Apollo LM and Surveyor turned on ball joints and lay on the
/// ground) that part's outline is a circle of radius `r(d)`
/// ([`Soil::contact_radius`]). A pad whose joint's limit holds it tilted
/// by `τ` from the normal bears on the outline [`Soil::bearing_area_m2`]
/// computes for the tilted shape.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum PadShape {
    /// A flat disc: `r(d) = R` from first contact.
    #[default]
    Flat,
    /// Dished, an inverted sailor's hat (Viking): a flat base of radius
    /// `r_b`, a conical crown wall rising `h` to the rim of radius `R`:
    /// `r(d) = r_b + (R − r_b) min(d/h, 1)`.
    Dished {
        /// Base radius r_b, m.
        base_radius_m: f64,
        /// Crown height h, m.
        crown_height_m: f64,
    },
    /// A spherical cap of radius `ρ` out to the rim:
    /// `r(d) = min(√(2 ρ d − d²), R)`.
    Spherical {
        /// Sphere radius ρ (≥ R), m.
        sphere_radius_m: f64,
    },
}

/// Memory of one pad's contact (per landing).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactState {
    /// Deepest penetration so far in the footprint under the pad (crater
    /// depth), m.
    pub crater_depth_m: f64,
    /// Static normal force on the loading curve at the crater depth, N.
    pub crater_force_n: f64,
    /// Depth where the pad ended its last step, m.
    pub last_depth_m: f64,
    /// Static force there, N.
    pub last_force_n: f64,
    /// Centre of the footprint under the pad (surface coordinates), m, once
    /// the pad has entered the soil.
    pub footprint_xy_m: Option<Vector2<f64>>,
    /// Whether the pad was moving into the soil (reloading) at its last
    /// step, below the crater depth.
    pub reloading: bool,
    /// The reversal points of the open hysteresis branches (depth m,
    /// force N), innermost last (Masing's return-point memory).
    pub turns: [(f64, f64); TURNS],
    /// How many of `turns` are open.
    pub open_turns: usize,
    /// Stick anchor in surface coordinates, m.
    pub anchor_m: Vector2<f64>,
    /// Whether the anchor has been set since the pad last left the soil.
    pub anchored: bool,
    /// Whether the pad slipped in the last evaluation.
    pub slipping: bool,
    /// Distance the anchor has slid, m.
    pub slide_m: f64,
}

/// Penetration rate at which a soil's static strength is measured, m/s:
/// the standard cone penetration rate, 20 mm/s (ASTM D5778). Above it the
/// bearing capacity grows with `log₁₀(r/r₀)` ([`NormalLaw::BearingCapacity`]).
pub const REFERENCE_RATE_MPS: f64 = 0.02;

/// Most open reversal points of the reloading loop a contact remembers.
pub const TURNS: usize = 8;

/// A footprint a pad left in the ground: where it is and the crater it
/// keeps (surface coordinates).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Footprint {
    /// Centre, m.
    pub xy_m: Vector2<f64>,
    /// Crater depth below the undisturbed surface, m.
    pub depth_m: f64,
    /// Static force on the loading curve at that depth, N.
    pub force_n: f64,
}

/// How many of the footprints a pad left the ground remembers (the most
/// recent; a pad ploughing a trench leaves one per pad radius).
pub const FOOTPRINTS: usize = 8;

/// The footprints one pad left in the ground over a landing (the ground
/// frame's record; fixed size, no allocation in the step).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GroundRecord {
    prints: [Footprint; FOOTPRINTS],
    /// Footprints left in all (the record keeps the last [`FOOTPRINTS`]).
    pub left: usize,
}

impl GroundRecord {
    /// The footprints remembered, oldest first.
    pub fn footprints(&self) -> impl Iterator<Item = &Footprint> {
        let n = self.left.min(FOOTPRINTS);
        (self.left - n..self.left).map(move |i| &self.prints[i % FOOTPRINTS])
    }

    fn push(&mut self, f: Footprint) {
        self.prints[self.left % FOOTPRINTS] = f;
        self.left += 1;
    }

    /// The most recent footprint whose centre is within `radius` of `xy`.
    fn under(&self, xy: &Vector2<f64>, radius: f64) -> Option<Footprint> {
        let n = self.left.min(FOOTPRINTS);
        (self.left - n..self.left)
            .rev()
            .map(|i| self.prints[i % FOOTPRINTS])
            .find(|f| (f.xy_m - xy).norm() <= radius)
    }
}

pub use super::bearing::{bearing_factors, effective_friction_angle, BearingFactors};

impl Soil {
    /// The soil on ground whose normal is `cos β = normal_up` from the
    /// vertical: the bearing-capacity law with Vesić's inclination factors
    /// ([`BearingFactors::on_incline`]). The pressure–cutoff law is a
    /// measured pressure–depth curve and stays as given; rigid ground has no
    /// strength.
    pub fn on_incline(&self, normal_up: f64) -> Soil {
        let mut soil = *self;
        if let NormalLaw::BearingCapacity {
            friction_angle_rad,
            factors,
            ..
        } = &mut soil.normal
        {
            *factors = factors.on_incline(*friction_angle_rad, normal_up);
        }
        soil
    }

    /// Pad area (the rim's disc), m².
    pub fn pad_area_m2(&self) -> f64 {
        0.25 * std::f64::consts::PI * self.pad_diameter_m * self.pad_diameter_m
    }

    /// This soil under a pad tilted `tilt_rad` from the surface normal
    /// (`0`: lying on it): the bearing outline, the footing's width and the
    /// ploughing face are the tilted pad's; the bearing factors stay the
    /// ground's inclination's ([`Soil::on_incline`]), the tilted base's own
    /// factor is not applied. The pad's point (its joint, where the struts
    /// meet) stays its lowest point, as the base's centre is for a pad
    /// lying flat: the lever of a tilted rim about the joint (up to
    /// `R sin τ`) is not in the leg geometry.
    pub fn tilted(&self, tilt_rad: f64) -> Soil {
        Soil { tilt_rad, ..*self }
    }

    /// Radius of the pad's outline at the undisturbed surface when its
    /// lowest point is `d` deep ([`PadShape`]), m; zero above the surface.
    /// A tilted pad's outline is no circle: the radius of the circle of its
    /// area.
    pub fn contact_radius(&self, d: f64) -> f64 {
        let rim = 0.5 * self.pad_diameter_m;
        if d <= 0.0 {
            return 0.0;
        }
        if self.tilt_rad > 0.0 {
            return (self.bearing_area_m2(d) / std::f64::consts::PI).sqrt();
        }
        match self.shape {
            PadShape::Flat => rim,
            PadShape::Dished {
                base_radius_m,
                crown_height_m,
            } => base_radius_m + (rim - base_radius_m) * (d / crown_height_m).min(1.0),
            PadShape::Spherical { sphere_radius_m } => {
                let h = sphere_radius_m - (sphere_radius_m * sphere_radius_m - rim * rim).sqrt();
                if d >= h {
                    rim
                } else {
                    (d * (2.0 * sphere_radius_m - d)).sqrt()
                }
            }
        }
    }

    /// Bearing area at penetration `d`: the outline of the part of the pad
    /// below the undisturbed surface projected on it, `π r(d)²` for a pad
    /// lying on the surface, m² (tilted: `pad_shape::tilted_area`).
    pub fn bearing_area_m2(&self, d: f64) -> f64 {
        if d <= 0.0 {
            return 0.0;
        }
        if self.tilt_rad > 0.0 {
            return super::pad_shape::tilted_area(
                self.shape,
                0.5 * self.pad_diameter_m,
                self.tilt_rad,
                d,
            );
        }
        match self.shape {
            PadShape::Flat => self.pad_area_m2(),
            _ => {
                let r = self.contact_radius(d);
                std::f64::consts::PI * r * r
            }
        }
    }

    /// Static normal force on the virgin loading curve at penetration `d`, N.
    pub fn loading_force(&self, d: f64) -> f64 {
        self.loading(d).0
    }

    /// [`Soil::loading_force`] and the bearing area it acts on, `(N, m²)`.
    fn loading(&self, d: f64) -> (f64, f64) {
        if d <= 0.0 {
            return (0.0, 0.0);
        }
        let area = self.bearing_area_m2(d);
        let force = match self.normal {
            NormalLaw::PressureCutoff {
                cutoff_pressure_pa,
                cutoff_depth_m,
            } => area * cutoff_pressure_pa * (d / cutoff_depth_m).min(1.0),
            NormalLaw::BearingCapacity {
                unit_weight_n_m3: gamma,
                failure_settlement_m,
                cohesion_pa: c,
                factors: f,
                ..
            } => {
                // The footing's width is the bearing outline's (tilted:
                // that of the circle of its area).
                let b = if self.tilt_rad > 0.0 {
                    2.0 * (area / std::f64::consts::PI).sqrt()
                } else {
                    2.0 * self.contact_radius(d)
                };
                let depth_ratio = (d / b).min(1.0);
                let dq = 1.0 + f.dq_slope * depth_ratio;
                // Cohesion term (Vesić): N_c = (N_q − 1) cot φ,
                // s_c = 1 + N_q/N_c, d_c = 1 + 0.4 min(D/B, 1).
                let cohesion = c * f.nc_sc * (1.0 + 0.4 * depth_ratio);
                let ultimate = gamma * d * f.nq_sq * dq + gamma * b * f.surface + cohesion;
                let mobilised = 1.0 - (-3.0 * d / failure_settlement_m).exp();
                area * ultimate * mobilised
            }
            NormalLaw::Rigid => 0.0,
        };
        (force, area)
    }

    /// Normal force at penetration `d` and rate `r`, updating the crater
    /// memory (the caller evaluates trial depths on a copy and commits the
    /// step's end on the pad's own memory). The force is never negative.
    ///
    /// Below the crater depth `d_c` (force `F_c`, floor `d_f = d_c − F_c/k_u`
    /// with `k_u` = `unloading_stiffness_n_per_m`, the secant slope of a full
    /// unload) the soil is elastic with hysteresis, Masing's rule on the
    /// branch shape `φ(s) = 1 − (1 − s)²` (stiff at a reversal, twice the
    /// secant slope, and flat where it meets its target):
    ///
    /// a branch from its reversal point `(d_s, F_s)` to its target
    /// `(d_g, F_g)` is `F = F_s + (F_g − F_s) φ((d − d_s)/(d_g − d_s))`. The
    /// target is the previous reversal (Masing's return-point memory): the
    /// floor `(d_f, 0)` for the first unload from the crater point, the
    /// crater point for a reload from the floor; past its target a branch
    /// goes on along the one it interrupted, and past the crater point the
    /// virgin curve takes over. Unloading runs below and reloading above
    /// the chord between the same points, so every closed cycle dissipates;
    /// a full one, crater point to the floor and back, dissipates
    /// `F_c (d_c − d_f)/3 = F_c²/(3 k_u)`.
    pub fn normal_force(&self, st: &mut ContactState, d: f64, r: f64) -> f64 {
        match self.normal {
            // The constraint's force is the footpad step's impulse.
            NormalLaw::Rigid => 0.0,
            _ => {
                // The dynamic term sees the crater before this depth.
                let dynamic = self.dynamic_force(st, d, r, None);
                self.static_force(st, d) + dynamic
            }
        }
    }

    /// [`Soil::normal_force`] at a trial depth, without moving the memory.
    pub fn normal_force_at(&self, st: &ContactState, d: f64, r: f64) -> f64 {
        match self.normal {
            NormalLaw::Rigid => 0.0,
            // On the virgin curve the rate term scales the same static force.
            _ if d >= st.crater_depth_m => {
                let virgin = self.loading(d);
                virgin.0 + self.dynamic_force(st, d, r, Some(virgin))
            }
            _ => self.static_force_at(st, d) + self.dynamic_force(st, d, r, None),
        }
    }

    /// The dynamic terms while the pad penetrates virgin soil, N: the
    /// strain-rate factor on the static force, `(f(r) − 1) F(d)`, and the
    /// soil's inertia, `½ C_d ρ r² A` (see the module doc). `virgin` is
    /// `(F(d), A(d))` when the caller has them ([`Soil::loading`]).
    fn dynamic_force(&self, st: &ContactState, d: f64, r: f64, virgin: Option<(f64, f64)>) -> f64 {
        match self.normal {
            NormalLaw::BearingCapacity {
                density_kg_m3,
                drag_coefficient,
                rate_coefficient,
                ..
            } if d > 0.0 && r > 0.0 && d >= st.crater_depth_m - DEPTH_ROUND_OFF_M => {
                let (rate, area) = if r > REFERENCE_RATE_MPS {
                    let (f, area) = virgin.unwrap_or_else(|| self.loading(d));
                    (
                        rate_coefficient * (r / REFERENCE_RATE_MPS).log10() * f,
                        area,
                    )
                } else {
                    (0.0, virgin.map_or_else(|| self.bearing_area_m2(d), |v| v.1))
                };
                rate + 0.5 * drag_coefficient * density_kg_m3 * r * r * area
            }
            _ => 0.0,
        }
    }

    /// The static force of the hysteresis law (see [`Soil::normal_force`])
    /// at depth `d`, moving the memory there. Masing's rules: a reversal
    /// opens a branch from its point towards the previous reversal (the
    /// crater point or the floor for the outermost), and a branch that
    /// reaches its target closes that inner loop and goes on along the
    /// branch it interrupted.
    fn static_force(&self, st: &mut ContactState, d: f64) -> f64 {
        let d_c = st.crater_depth_m;
        if d >= d_c {
            let f = self.loading_force(d);
            *st = ContactState {
                crater_depth_m: d,
                crater_force_n: f,
                last_depth_m: d,
                last_force_n: f,
                reloading: true,
                open_turns: 0,
                ..*st
            };
            return f;
        }
        let floor = self.floor_depth(st);
        if d <= floor {
            st.open_turns = 0;
            st.reloading = false;
            st.last_depth_m = d;
            st.last_force_n = 0.0;
            return 0.0;
        }
        let down = d >= st.last_depth_m;
        if down != st.reloading {
            // A reversal (none from above the floor: the reload starts
            // there).
            if st.last_depth_m > floor {
                if st.open_turns == TURNS {
                    // Full: the innermost (smallest) loop is forgotten,
                    // keeping the turns alternating.
                    st.open_turns -= 2;
                }
                st.turns[st.open_turns] = (st.last_depth_m, st.last_force_n);
                st.open_turns += 1;
            }
            st.reloading = down;
        }
        let (force, open) = self.branch(st, st.open_turns, None, d, down, floor);
        st.open_turns = open;
        st.last_depth_m = d;
        st.last_force_n = force;
        force
    }

    /// The static force at `d` without moving the memory (a trial depth
    /// of the footpad's step), N.
    pub fn static_force_at(&self, st: &ContactState, d: f64) -> f64 {
        if d >= st.crater_depth_m {
            return self.loading_force(d);
        }
        let floor = self.floor_depth(st);
        if d <= floor {
            return 0.0;
        }
        let down = d >= st.last_depth_m;
        let (mut open, mut extra) = (st.open_turns, None);
        if down != st.reloading && st.last_depth_m > floor {
            if open == TURNS {
                open -= 2;
            }
            extra = Some((st.last_depth_m, st.last_force_n));
        }
        self.branch(st, open, extra, d, down, floor).0
    }

    /// The hysteresis branch through `d` given the open turns (`open` of
    /// `st.turns`, then `extra` if a reversal is pending): the force and
    /// how many of `st.turns` stay open.
    fn branch(
        &self,
        st: &ContactState,
        mut open: usize,
        mut extra: Option<(f64, f64)>,
        d: f64,
        down: bool,
        floor: f64,
    ) -> (f64, usize) {
        let bound = |down: bool| {
            if down {
                (st.crater_depth_m, st.crater_force_n)
            } else {
                (floor, 0.0)
            }
        };
        let turn = |i: usize, open: usize, extra: Option<(f64, f64)>| -> (f64, f64) {
            // The i-th turn from the innermost (0 = innermost).
            match extra {
                Some(e) if i == 0 => e,
                Some(_) => st.turns[open - i],
                None => st.turns[open - 1 - i],
            }
        };
        let (start, target) = loop {
            let n = open + usize::from(extra.is_some());
            let start = if n > 0 {
                turn(0, open, extra)
            } else {
                bound(!down)
            };
            let target = if n > 1 {
                turn(1, open, extra)
            } else {
                bound(down)
            };
            let passed = if down { d >= target.0 } else { d <= target.0 };
            if n > 1 && passed {
                // Two turns close: the extra one (if any) and one stored,
                // or two stored.
                if extra.take().is_some() {
                    open -= 1;
                } else {
                    open -= 2;
                }
                continue;
            }
            break (start, target);
        };
        let span = target.0 - start.0;
        let s = if span != 0.0 {
            ((d - start.0) / span).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let force = (start.1 + (target.1 - start.1) * (1.0 - (1.0 - s) * (1.0 - s))).max(0.0);
        (force, open)
    }

    /// Depth of the crater floor: where a full unload from the crater point
    /// reaches zero force, `d_c − F_c/k_u`, m. A pad above it is off the
    /// soil.
    pub fn floor_depth(&self, st: &ContactState) -> f64 {
        match self.normal {
            NormalLaw::Rigid => 0.0,
            _ => st.crater_depth_m - st.crater_force_n / self.unloading_stiffness_n_per_m,
        }
    }

    /// The pad ends a step at `xy` (surface coordinates), depth `d`:
    /// footprints stay in the ground. The first entry into the soil makes
    /// the footprint under the pad; once the pad's centre is more than a
    /// pad radius from it, the footprint is left in `record` with its
    /// crater, and the pad meets the ground there: a footprint it left
    /// before (it reloads on that crater's unloading line), or undisturbed
    /// soil, on the virgin curve at the pad's depth (a buried pad ploughing
    /// sideways cuts a trench at its depth; one that hopped lands on the
    /// surface).
    pub fn move_pad(
        &self,
        st: &mut ContactState,
        record: &mut GroundRecord,
        xy: Vector2<f64>,
        d: f64,
    ) {
        if self.normal == NormalLaw::Rigid {
            return;
        }
        let radius = 0.5 * self.pad_diameter_m;
        if let Some(centre) = st.footprint_xy_m {
            if (xy - centre).norm() <= radius {
                return;
            }
            if st.crater_depth_m > 0.0 {
                record.push(Footprint {
                    xy_m: centre,
                    depth_m: st.crater_depth_m,
                    force_n: st.crater_force_n,
                });
            }
        } else if d <= 0.0 && st.crater_depth_m <= 0.0 && record.left == 0 {
            // Above undisturbed ground, nothing made yet.
            return;
        }
        let (crater, force, centre) = match record.under(&xy, radius) {
            Some(f) => (f.depth_m, f.force_n, Some(f.xy_m)),
            None => {
                let fresh = d.max(0.0);
                (fresh, self.loading_force(fresh), (d > 0.0).then_some(xy))
            }
        };
        // At the crater point, then unloaded from it to the pad's depth.
        let mut fresh = ContactState {
            crater_depth_m: crater,
            crater_force_n: force,
            last_depth_m: crater,
            last_force_n: force,
            reloading: true,
            open_turns: 0,
            footprint_xy_m: centre,
            ..*st
        };
        if d < crater {
            self.static_force(&mut fresh, d);
        }
        *st = fresh;
    }

    /// Ploughing: the passive resistance of the soil ahead of a buried pad
    /// moving sideways at depth `d`, N. Rankine's passive pressure with
    /// cohesion (Bell), `p(z) = γ z K_p + 2 c √K_p`, `K_p = tan²(45° + φ/2)`,
    /// on the pad's leading face over the buried depth, whose width at
    /// depth `z` below the surface is the pad's diameter there,
    /// `w(z) = 2 r(d − z)` ([`Soil::contact_radius`]; a tilted pad's the
    /// width of the circle of its outline's area, whatever way it ploughs):
    /// `R = ∫₀^d p(z) w(z) dz`, for a flat disc `B (½ γ d² K_p + 2 c √K_p d)`
    /// (Gauss–Legendre, exact for the disc and the dish's straight wall on
    /// each side of its crown). It adds to the Coulomb friction of
    /// the base in the footpad's cone (`|P_t| ≤ μ Pₙ + R dt`), so a buried
    /// pad holds or ploughs against it; its work is in the ground's
    /// tangential work (`friction_energy_j`). Pressure–cutoff soil names no
    /// strength parameters, so it has none.
    pub fn passive_resistance(&self, d: f64) -> f64 {
        match self.normal {
            NormalLaw::BearingCapacity {
                unit_weight_n_m3: gamma,
                cohesion_pa: c,
                factors,
                ..
            } if d > 0.0 => {
                let kp = factors.kp;
                let pressure = |z: f64| gamma * z * kp + 2.0 * c * kp.sqrt();
                let face = |a: f64, b: f64| -> f64 {
                    // Three-point Gauss–Legendre on [a, b] (exact to
                    // degree 5: the pressure is linear, the width linear
                    // on each piece of a dish, smooth on a sphere).
                    let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
                    let x = h * 0.6f64.sqrt();
                    h * (5.0 / 9.0
                        * (pressure(m - x) * 2.0 * self.contact_radius(d - (m - x))
                            + pressure(m + x) * 2.0 * self.contact_radius(d - (m + x)))
                        + 8.0 / 9.0 * pressure(m) * 2.0 * self.contact_radius(d - m))
                };
                match self.shape {
                    PadShape::Flat if self.tilt_rad == 0.0 => {
                        self.pad_diameter_m * (0.5 * gamma * d * d * kp + 2.0 * c * kp.sqrt() * d)
                    }
                    // Tilted: the equivalent circle's width varies with
                    // no kink at a known depth; two pieces.
                    _ if self.tilt_rad > 0.0 => face(0.0, 0.5 * d) + face(0.5 * d, d),
                    PadShape::Dished { crown_height_m, .. } if d > crown_height_m => {
                        // The rim's depth splits the face at its kink.
                        let split = d - crown_height_m;
                        face(0.0, split) + face(split, d)
                    }
                    _ => face(0.0, d),
                }
            }
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cutoff() -> Soil {
        Soil {
            normal: NormalLaw::PressureCutoff {
                cutoff_pressure_pa: 1e5,
                cutoff_depth_m: 0.05,
            },
            pad_diameter_m: 0.3,
            shape: PadShape::Flat,
            unloading_stiffness_n_per_m: 1e7,
            friction_coefficient: 0.5,
            tilt_rad: 0.0,
        }
    }

    #[test]
    fn pressure_rises_then_cuts_off_and_crater_is_remembered() {
        let soil = cutoff();
        let a = soil.pad_area_m2();
        let mut st = ContactState::default();
        assert!((soil.normal_force(&mut st, 0.025, 0.1) - 0.5e5 * a).abs() < 1e-9);
        assert!((soil.normal_force(&mut st, 0.08, 0.1) - 1e5 * a).abs() < 1e-9);
        // Unload stiffly: twice the secant slope at the reversal.
        let f = soil.normal_force(&mut st, 0.08 - 1e-4, -0.1);
        let s = 1e-4 / (1e5 * a / 1e7);
        assert!((f - 1e5 * a * (1.0 - s) * (1.0 - s)).abs() < 1e-6);
        // Fully unloaded above the floor, and the crater stays.
        assert_eq!(soil.normal_force(&mut st, 0.0, -0.1), 0.0);
        assert!((st.crater_depth_m - 0.08).abs() < 1e-15);
        assert!((soil.floor_depth(&st) - (0.08 - 1e5 * a / 1e7)).abs() < 1e-12);
        // Reload elastically back to the cutoff force at the crater depth.
        assert!((soil.normal_force(&mut st, 0.08, 0.1) - 1e5 * a).abs() < 1e-9);
    }

    /// A full unload-reload cycle below the crater dissipates the law's
    /// loop, `F_c²/(3 k_u)` (trapezoid sum over small steps); small cycles
    /// anywhere inside it dissipate too (never a gain); the reload starts
    /// at twice the secant slope and meets the crater point.
    #[test]
    fn reloading_is_plastic_with_the_documented_loop() {
        let soil = cutoff();
        let k = soil.unloading_stiffness_n_per_m;
        let cycle = |bottom: f64| -> (f64, f64, f64) {
            let mut st = ContactState::default();
            let f_c = soil.normal_force(&mut st, 0.06, 0.0);
            let (mut work, mut d, mut f) = (0.0, 0.06, f_c);
            let n = 20_000;
            let path: Vec<f64> = (1..=n)
                .map(|i| 0.06 - (0.06 - bottom) * i as f64 / n as f64)
                .chain((1..=n).map(|i| bottom + (0.06 - bottom) * i as f64 / n as f64))
                .collect();
            for &x in &path {
                let g = soil.normal_force(&mut st, x, 0.0);
                // Work done on the soil by the pad.
                work += 0.5 * (f + g) * (x - d);
                d = x;
                f = g;
            }
            (work, f_c, f)
        };
        // From the crater to well above the floor and back.
        let (work, f_c, f_end) = cycle(0.0);
        assert!((f_end - f_c).abs() < 1e-9 * f_c);
        let loop_ = f_c * f_c / (3.0 * k);
        assert!((work - loop_).abs() < 1e-3 * loop_, "{work} vs {loop_}");
        // A partial unload and reload dissipates, less than the full loop.
        let (work, _, _) = cycle(0.06 - 0.5 * f_c / k);
        assert!(work > 0.0 && work < loop_, "{work}");
        // Small cycles inside the loop, each dissipating.
        let mut st = ContactState::default();
        soil.normal_force(&mut st, 0.06, 0.0);
        let floor = 0.06 - f_c / k;
        for i in 0..200 {
            let (a, b) = (
                floor + (0.06 - floor) * (0.2 + 0.6 * ((i * 37) % 100) as f64 / 100.0),
                floor + (0.06 - floor) * (0.1 + 0.3 * ((i * 53) % 100) as f64 / 100.0),
            );
            let (hi, lo) = (a.max(b), a.min(b));
            let mut work = 0.0;
            // To the cycle's top first (not counted), then down and back.
            soil.normal_force(&mut st, hi, 0.0);
            let mut x0 = hi;
            let mut f0 = soil.normal_force(&mut st, x0, 0.0);
            for &x in [lo, hi].iter() {
                let n = 400;
                for j in 1..=n {
                    let y = x0 + (x - x0) * j as f64 / n as f64;
                    // The trial evaluation agrees with the committing one.
                    let trial = soil.normal_force_at(&st, y, 0.0);
                    let f1 = soil.normal_force(&mut st, y, 0.0);
                    assert_eq!(trial, f1);
                    work += 0.5 * (f0 + f1) * (y - (x0 + (x - x0) * (j - 1) as f64 / n as f64));
                    f0 = f1;
                }
                x0 = x;
            }
            assert!(
                work > -1e-9 * f_c * (0.06 - floor),
                "cycle {i}: work {work}"
            );
        }
        // Stiff at the start of the reload: twice the unloading slope.
        let mut st = ContactState::default();
        soil.normal_force(&mut st, 0.06, 0.0);
        soil.normal_force(&mut st, 0.0, 0.0);
        let floor = soil.floor_depth(&st);
        let f = soil.normal_force(&mut st.clone(), floor + 1e-8, 0.0);
        assert!((f / 1e-8 - 2.0 * k).abs() < 1e-3 * k, "{}", f / 1e-8);
    }

    #[test]
    fn bearing_factors_match_tables() {
        // Vesić's table at φ = 30°: N_q = 18.40, N_γ = 22.40.
        let (nq, ng) = bearing_factors(30f64.to_radians());
        assert!((nq - 18.40).abs() < 0.01, "{nq}");
        assert!((ng - 22.40).abs() < 0.01, "{ng}");
        // Loose soil: local shear.
        let phi = 36f64.to_radians();
        let loose = effective_friction_angle(phi, 0.2);
        assert!((loose.tan() - 2.0 / 3.0 * phi.tan()).abs() < 1e-12);
        assert_eq!(effective_friction_angle(phi, 0.9), phi);
        let mid = effective_friction_angle(phi, 0.5);
        assert!((mid - 0.5 * (loose + phi)).abs() < 1e-12);
    }

    #[test]
    fn bearing_capacity_closed_form_at_one_depth() {
        let phi = 35f64.to_radians();
        let gamma = 1500.0 * 3.71;
        let soil = Soil {
            normal: NormalLaw::BearingCapacity {
                friction_angle_rad: phi,
                density_kg_m3: 1500.0,
                unit_weight_n_m3: gamma,
                drag_coefficient: 2.0,
                cohesion_pa: 0.0,
                factors: BearingFactors::new(phi),
                failure_settlement_m: 0.045,
                rate_coefficient: 0.1,
            },
            ..cutoff()
        };
        let (b, d) = (0.3, 0.06);
        let (nq, ng) = bearing_factors(phi);
        let dq = 1.0 + 2.0 * phi.tan() * (1.0 - phi.sin()).powi(2) * d / b;
        let q = gamma * d * nq * (1.0 + phi.tan()) * dq + 0.5 * gamma * b * ng * 0.6;
        // Mobilised over s_f = 4.5 cm: 1 − e^{−3 d/s_f} of it at 6 cm.
        let q = q * (1.0 - (-3.0 * d / 0.045f64).exp());
        let mut st = ContactState::default();
        let f = soil.normal_force(&mut st, d, 0.0);
        assert!((f - q * soil.pad_area_m2()).abs() < 1e-9 * f);
        // Penetrating at 2 m/s: the rate factor 1 + 0.1 log₁₀(2/0.02) =
        // 1.2 on the static force, plus the soil's inertia ½ C_d ρ v² A.
        let f2 = soil.normal_force(&mut st, d, 2.0);
        let inertia = 0.5 * 2.0 * 1500.0 * 4.0 * soil.pad_area_m2();
        assert!(
            (f2 - 1.2 * f - inertia).abs() < 1e-9 * f,
            "{f2} vs {}",
            1.2 * f + inertia
        );
        // Slower than the reference rate: static.
        let f3 = soil.normal_force(&mut st, d, 0.01);
        let inertia = 0.5 * 2.0 * 1500.0 * 1e-4 * soil.pad_area_m2();
        assert!((f3 - f - inertia).abs() < 1e-9 * f);
        // The mobilisation is smooth from the surface: no jump at contact.
        let tiny = soil.loading_force(1e-6);
        assert!(tiny < 1e-3 * soil.loading_force(0.045), "{tiny}");
        assert!(soil.passive_resistance(d) > 0.0);
    }

    /// Vesić's inclination factors against their closed forms: at β = 20°
    /// on φ = 30° the cohesionless bearing is `(1 − tan β)² (1 − β tan φ)²`
    /// of the level ground's at every depth; cohesion's share falls by
    /// `Π (x N_q − 1)/(N_q − 1)`; level ground is unchanged; a face
    /// steeper than φ bears as one at φ; bearing falls with the slope.
    #[test]
    fn bearing_on_an_incline_follows_vesic_factors() {
        let phi = 30f64.to_radians();
        let level = |c: f64, gamma: f64| Soil {
            normal: NormalLaw::BearingCapacity {
                friction_angle_rad: phi,
                density_kg_m3: 1500.0,
                unit_weight_n_m3: gamma,
                drag_coefficient: 0.0,
                cohesion_pa: c,
                factors: BearingFactors::new(phi),
                failure_settlement_m: 0.045,
                rate_coefficient: 0.0,
            },
            ..cutoff()
        };
        let beta = 20f64.to_radians();
        let (g, b) = ((1.0 - beta.tan()).powi(2), (1.0 - beta * phi.tan()).powi(2));
        let sand = level(0.0, 5500.0);
        let sloped = sand.on_incline(beta.cos());
        for d in [0.005, 0.03, 0.2] {
            let ratio = sloped.loading_force(d) / sand.loading_force(d);
            assert!((ratio - g * b).abs() < 1e-12, "{d} m: {ratio} vs {}", g * b);
        }
        assert!((g * b - 0.26).abs() < 0.01, "{}", g * b);
        // Cohesion only (weightless soil): its own factors.
        let clay = level(2000.0, 0.0);
        let (nq, _) = bearing_factors(phi);
        let xc = |x: f64| (x * nq - 1.0) / (nq - 1.0);
        let ratio = clay.on_incline(beta.cos()).loading_force(0.05) / clay.loading_force(0.05);
        assert!((ratio - xc(g) * xc(b)).abs() < 1e-12, "{ratio}");
        // Level ground: the same law.
        assert_eq!(sand.on_incline(1.0), sand);
        // Steeper than φ: the factors at φ.
        let at_phi = sand.on_incline(phi.cos()).loading_force(0.05);
        let steep = sand
            .on_incline(40f64.to_radians().cos())
            .loading_force(0.05);
        assert!(
            (steep - at_phi).abs() < 1e-12 * at_phi,
            "{steep} vs {at_phi}"
        );
        let mut last = f64::INFINITY;
        for deg in 0..=30 {
            let f = sand
                .on_incline(f64::from(deg).to_radians().cos())
                .loading_force(0.05);
            assert!(f < last || deg == 0, "{deg} deg: {f} after {last}");
            last = f;
        }
        // Pressure–cutoff is a measured curve: unchanged.
        assert_eq!(cutoff().on_incline(beta.cos()), cutoff());
    }

    fn bearing(shape: PadShape) -> Soil {
        let phi = 33f64.to_radians();
        Soil {
            normal: NormalLaw::BearingCapacity {
                friction_angle_rad: phi,
                density_kg_m3: 1500.0,
                unit_weight_n_m3: 1500.0 * 3.71,
                drag_coefficient: 2.0,
                cohesion_pa: 1000.0,
                factors: BearingFactors::new(phi),
                failure_settlement_m: 0.06,
                rate_coefficient: 0.1,
            },
            pad_diameter_m: 0.42,
            shape,
            ..cutoff()
        }
    }

    /// The pad's outline at the surface: a disc from first contact; the
    /// dish's base, then its crown wall widening linearly to the rim at
    /// the crown height; a spherical cap's `√(2ρd − d²)` to the rim. The
    /// bearing area is `π r²`, so a dished pad bears on its base first.
    #[test]
    fn pad_shapes_bear_on_their_outline() {
        let flat = bearing(PadShape::Flat);
        assert_eq!(flat.contact_radius(1e-6), 0.21);
        assert_eq!(flat.contact_radius(-1e-6), 0.0);
        let dish = bearing(PadShape::Dished {
            base_radius_m: 0.1,
            crown_height_m: 0.05,
        });
        assert!((dish.contact_radius(1e-9) - 0.1).abs() < 1e-6);
        assert!((dish.contact_radius(0.025) - 0.155).abs() < 1e-12);
        assert_eq!(dish.contact_radius(0.2), 0.21);
        let a = dish.bearing_area_m2(0.025);
        assert!((a - std::f64::consts::PI * 0.155 * 0.155).abs() < 1e-12);
        let sphere = bearing(PadShape::Spherical {
            sphere_radius_m: 0.5,
        });
        assert!((sphere.contact_radius(0.01) - (0.01f64 * 0.99).sqrt()).abs() < 1e-12);
        let cap = 0.5 - (0.25f64 - 0.21 * 0.21).sqrt();
        assert_eq!(sphere.contact_radius(cap + 1e-9), 0.21);
        assert!((sphere.contact_radius(cap - 1e-12) - 0.21).abs() < 1e-6);
        // At one depth the dish bears less than the disc, the same once
        // the rim is in.
        assert!(dish.loading_force(0.02) < flat.loading_force(0.02));
        let (d, f) = (0.1, flat.loading_force(0.1));
        assert!((dish.loading_force(d) - f).abs() < 1e-12 * f);
    }

    /// Ploughing on a shaped face, `∫₀^d p(z) 2 r(d − z) dz`: the disc's
    /// closed form, and for the dish and the sphere a fine midpoint sum.
    #[test]
    fn ploughing_face_follows_the_pad_shape() {
        let shapes = [
            PadShape::Flat,
            PadShape::Dished {
                base_radius_m: 0.1,
                crown_height_m: 0.05,
            },
            PadShape::Spherical {
                sphere_radius_m: 0.5,
            },
        ];
        for shape in shapes {
            let soil = bearing(shape);
            let NormalLaw::BearingCapacity {
                unit_weight_n_m3: gamma,
                cohesion_pa: c,
                factors,
                ..
            } = soil.normal
            else {
                unreachable!()
            };
            for d in [0.02, 0.05, 0.12] {
                let n = 200_000;
                let h = d / n as f64;
                let sum: f64 = (0..n)
                    .map(|i| {
                        let z = (i as f64 + 0.5) * h;
                        let p = gamma * z * factors.kp + 2.0 * c * factors.kp.sqrt();
                        p * 2.0 * soil.contact_radius(d - z) * h
                    })
                    .sum();
                let r = soil.passive_resistance(d);
                // The sphere's width has a square-root tip at its lowest
                // point, which three Gauss points see within 1 %.
                let tol = if matches!(shape, PadShape::Spherical { .. }) {
                    1e-2
                } else {
                    1e-9
                };
                assert!(
                    (r - sum).abs() < tol * sum,
                    "{shape:?} at {d}: {r} vs {sum}"
                );
                if shape == PadShape::Flat {
                    let b = 0.42;
                    let closed =
                        b * (0.5 * gamma * d * d * factors.kp + 2.0 * c * factors.kp.sqrt() * d);
                    assert!((r - closed).abs() < 1e-12 * closed);
                }
            }
        }
    }

    const DISH: PadShape = PadShape::Dished {
        base_radius_m: 0.1,
        crown_height_m: 0.05,
    };
    const SPHERE: PadShape = PadShape::Spherical {
        sphere_radius_m: 0.4,
    };

    /// Tilted, a flat pad bears on less at a given depth of its lowest
    /// point than lying flat, the more the more it tilts, and so does a
    /// dish while its crown wall is steeper than the tilt (past it the
    /// wall near the rim lies almost on the surface and bears more; a
    /// sphere bears the same until its rim, as the closed form says); the
    /// area grows with depth without a jump (the normal root needs a
    /// continuous law).
    #[test]
    fn a_tilted_pad_bears_on_less_and_its_area_is_continuous() {
        for (shape, tilts) in [
            (PadShape::Flat, vec![0.0, 5.0, 15.0, 30.0, 60.0]),
            (DISH, vec![0.0, 5.0, 10.0, 15.0]),
        ] {
            let soil = bearing(shape);
            for d in [0.005, 0.02, 0.05] {
                let areas: Vec<f64> = tilts
                    .iter()
                    .map(|t: &f64| soil.tilted(t.to_radians()).bearing_area_m2(d))
                    .collect();
                assert!(
                    areas.windows(2).all(|w| w[1] < w[0]),
                    "{shape:?}, d {d}: {areas:?}"
                );
                let forces = (soil.loading_force(d), soil.tilted(0.2).loading_force(d));
                assert!(forces.1 < forces.0, "{shape:?}, d {d}: {forces:?}");
            }
        }
        for shape in [PadShape::Flat, DISH, SPHERE] {
            let soil = bearing(shape);
            let tilted = soil.tilted(20f64.to_radians());
            let mut last = 0.0;
            for k in 1..=4000 {
                let a = tilted.bearing_area_m2(k as f64 * 5e-5);
                assert!(a >= last - 1e-12, "{shape:?}: area falls at step {k}");
                assert!(
                    a - last < 0.02 * 0.1385,
                    "{shape:?}: area jumps at step {k}: {last} to {a}"
                );
                last = a;
            }
            assert!(tilted.passive_resistance(0.05) > 0.0);
        }
    }

    /// A vanishing tilt bears as the pad lying flat (the tilted outline's
    /// rule of `pad_shape` meets the level closed forms).
    #[test]
    fn a_vanishing_tilt_bears_as_the_level_pad() {
        let r = 0.21;
        for shape in [PadShape::Flat, DISH, SPHERE] {
            let soil = Soil {
                shape,
                pad_diameter_m: 2.0 * r,
                ..cutoff()
            };
            for d in [0.002, 0.01, 0.03, 0.08] {
                let (level, tilted) = (
                    soil.bearing_area_m2(d),
                    soil.tilted(1e-7).bearing_area_m2(d),
                );
                assert!(
                    (tilted - level).abs() <= 1e-4 * level,
                    "{shape:?}, d {d}: {tilted} against {level}"
                );
            }
        }
    }
}
