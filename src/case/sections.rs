//! The sections of the case file: one typed struct per `[section]`, each key defaulting to the
//! paper's baseline (Table 3 and section 3.3). SI units everywhere.

use crate::physics::materials::MaterialTable;
use crate::physics::size_distribution::SizeDistribution;
use serde::{Deserialize, Serialize};

/// The wedge fracture (paper Fig. 2). x runs along the fracture from the inlet, y across the
/// aperture, z up the height. The wedge is symmetric about the mid-plane y = 0: both faces
/// lean in by half the taper. (Single-phase pressure drops agree to 1e-5 with a one-flat-face
/// wedge; every backend gets this same shape.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fracture {
    /// Length along the flow, m.
    pub length: f64,
    /// Height (vertical), m.
    pub height: f64,
    /// Aperture at the inlet W_fi, m.
    pub inlet_width: f64,
    /// Aperture at the outlet, m.
    pub outlet_width: f64,
    /// Length of the straight inlet channel upstream of the fracture entrance, where the
    /// coupler inserts particles, m. Its aperture is the inlet width.
    pub inlet_channel_length: f64,
    /// The walls' Young's modulus, Pa, and Poisson's ratio (unset: the particles' own,
    /// `particles.youngs_modulus` and `particles.poisson_ratio`). TOML leaves an unset one
    /// out (no `skip_serializing_if`: the sealing monitor's checkpoint holds the fracture in
    /// bincode, which needs every field written).
    pub wall_youngs_modulus: Option<f64>,
    pub wall_poisson_ratio: Option<f64>,
}

impl Default for Fracture {
    fn default() -> Self {
        Fracture {
            length: 0.1,
            height: 0.0254,
            inlet_width: 1.0e-3,
            outlet_width: 0.34e-3,
            inlet_channel_length: 2.0e-3,
            wall_youngs_modulus: None,
            wall_poisson_ratio: None,
        }
    }
}

impl Fracture {
    /// Aperture w(x) of the linear wedge, m ([`crate::wedge`], x over the length
    /// first).
    pub fn aperture(&self, x: f64) -> f64 {
        crate::wedge::wedge_aperture_at_fraction(
            self.inlet_width,
            self.outlet_width,
            x / self.length,
        )
    }
    /// V_fracture = L H (w_in + w_out) / 2.
    pub fn volume(&self) -> f64 {
        self.length * self.height * 0.5 * (self.inlet_width + self.outlet_width)
    }
    /// Inlet cross-section area W_fi H.
    pub fn inlet_area(&self) -> f64 {
        self.inlet_width * self.height
    }
}

/// The structured hex mesh of the fracture: nx along, ny across the aperture, nz up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshSpec {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
}

impl Default for MeshSpec {
    fn default() -> Self {
        MeshSpec {
            nx: 50,
            ny: 1,
            nz: 13,
        }
    }
}

/// The drilling fluid: Newtonian, laminar, incompressible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fluid {
    /// Density, kg/m3 (the paper's table says kg/cm3; it means kg/m3).
    pub density: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Gravitational acceleration, m/s2, pointing down the fracture height (-z).
    pub gravity: f64,
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: 1700.0,
            viscosity: 0.01,
            gravity: 9.81,
        }
    }
}

/// How the inlet drives the flow (`[inlet] mode`, docs/case-files.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InletMode {
    /// A fixed interstitial velocity `velocity` (the flux eps U A falls as the inlet packs),
    /// as CFDEM and the paper have it.
    #[default]
    Velocity,
    /// A fixed volume rate of slurry `rate` (the pump): the inlet velocity is set every step
    /// to (1 - c) rate / (eps_in A), the pressure rises as the seal demands.
    Rate,
    /// A given inlet pressure (`pressure`, `pressure_ramp` or `pressure_table`): the flow
    /// follows.
    Pressure,
}

impl InletMode {
    pub fn as_str(&self) -> &'static str {
        match self {
            InletMode::Velocity => "velocity",
            InletMode::Rate => "rate",
            InletMode::Pressure => "pressure",
        }
    }
}

/// The inlet (x = 0): its mode and the value the mode fixes; the void fraction is
/// zeroGradient.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Inlet {
    pub mode: InletMode,
    /// Interstitial velocity along x, m/s: fixed in mode `velocity`; in mode `pressure` only
    /// the expected velocity the step estimates and the end-time estimate use.
    pub velocity: f64,
    /// Volume rate of slurry (fluid and particles), m3/s, in mode `rate`.
    pub rate: f64,
    /// Inlet dynamic pressure over the outlet's, Pa, in mode `pressure`: the constant, or the
    /// ramp's value at t = 0.
    pub pressure: f64,
    /// Rise of the inlet pressure, Pa/s, in mode `pressure` (0: constant).
    pub pressure_ramp: f64,
    /// Inlet pressure against time in mode `pressure`, rows [t s, p Pa] with t increasing,
    /// linear between rows and the last value held after the last row; instead of
    /// `pressure` and `pressure_ramp` where it has rows.
    pub pressure_table: Vec<[f64; 2]>,
}

impl Default for Inlet {
    fn default() -> Self {
        Inlet {
            mode: InletMode::Velocity,
            velocity: 1.0,
            rate: 0.0,
            pressure: 0.0,
            pressure_ramp: 0.0,
            pressure_table: Vec::new(),
        }
    }
}

impl Inlet {
    /// The inlet dynamic pressure at time `t` in mode `pressure`, Pa (None in the other
    /// modes).
    pub fn pressure_at(&self, t: f64) -> Option<f64> {
        if self.mode != InletMode::Pressure {
            return None;
        }
        table_value(&self.pressure_table, t).or(Some(self.pressure + self.pressure_ramp * t))
    }
}

/// Linear interpolation in a table of rows [t, value] with t increasing; the first value
/// before the first row, the last after the last.
pub fn table_value(table: &[[f64; 2]], t: f64) -> Option<f64> {
    let first = table.first()?;
    if t <= first[0] {
        return Some(first[1]);
    }
    for w in table.windows(2) {
        let ([t0, v0], [t1, v1]) = (w[0], w[1]);
        if t <= t1 {
            return Some(v0 + (v1 - v0) * (t - t0) / (t1 - t0));
        }
    }
    table.last().map(|r| r[1])
}

fn one() -> f64 {
    1.0
}

/// How the particle sizes are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SizeKind {
    /// One diameter, `diameter` (the paper's).
    #[default]
    Monodisperse,
    /// Diameters with their volume fractions (`diameters`, `volume_fractions`).
    Discrete,
    /// Log-normal by volume (`d50`, `geometric_sd`), truncated to [`d_min`, `d_max`].
    Lognormal,
}

impl SizeKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            SizeKind::Monodisperse => "monodisperse",
            SizeKind::Discrete => "discrete",
            SizeKind::Lognormal => "lognormal",
        }
    }
}

/// The LCM particles: spheres of one material, of one size or a size distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Particles {
    /// Density, kg/m3.
    pub density: f64,
    /// How the sizes are given (physics::size_distribution).
    pub size_distribution: SizeKind,
    /// Diameter, m (baseline 0.33 W_fi); size_distribution "monodisperse".
    pub diameter: f64,
    /// Diameters, m, and their fractions of the solid volume; size_distribution "discrete".
    pub diameters: Vec<f64>,
    pub volume_fractions: Vec<f64>,
    /// Median diameter by volume, m, and geometric standard deviation; truncated to
    /// [d_min, d_max], m; size_distribution "lognormal".
    pub d50: f64,
    pub geometric_sd: f64,
    pub d_min: f64,
    pub d_max: f64,
    /// The sizes downhole over the sizes as made: `conditions.size_factor` at the case's
    /// temperature (1 without), applied by [`Particles::sizes`]; not a key of its own.
    #[serde(skip, default = "one")]
    pub size_factor: f64,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Coefficient of restitution.
    pub restitution: f64,
    /// Particle-particle friction coefficient.
    pub friction: f64,
    /// Particle-wall friction coefficient.
    pub wall_friction: f64,
    /// Rolling friction coefficient (the paper's T_r); 0 = off.
    pub rolling_friction: f64,
    /// Resting particles sleep (native DEM only; DESIGN.md section 7): their contacts with
    /// other sleeping particles are held at their value at rest instead of recomputed.
    pub sleep: bool,
    /// A particle is calm while its speed, and its spin times its radius, stay under this,
    /// m/s.
    pub sleep_speed: f64,
    /// How long a particle stays calm before it sleeps, s.
    pub sleep_time: f64,
    /// A sleeping particle wakes when its contact force moves from its value at sleep by more
    /// than this times its contact-force scale (the sum of its contact forces' magnitudes at
    /// sleep); a calm particle's net force must also be under it to fall asleep.
    pub wake_tolerance: f64,
    /// A sleeping particle wakes when the fluid's force on it moves from its value at sleep by
    /// more than this fraction of it (with a floor of this fraction of the mean fluid force on
    /// a particle, for stagnant ones).
    pub wake_fluid_tolerance: f64,
    /// A calm particle with a contact above 0.9 of its Coulomb limit: `awake` keeps it awake
    /// (the default); `margin` lets it sleep and wake when its load moves by the margin left
    /// to that limit (at least 1 %; sleep/mod.rs). Written only when not `awake`.
    #[serde(skip_serializing_if = "NearLimit::is_awake")]
    pub sleep_near_limit: NearLimit,
    /// The blend's components, each with its fraction of the solid volume, its material and
    /// its sizes; a key a component leaves out is the value above (empty: every particle is
    /// of the material and sizes above).
    #[serde(rename = "component", skip_serializing_if = "Vec::is_empty")]
    pub components: Vec<Component>,
    /// The dissipative properties of listed pairs of components (or of a component and
    /// `"wall"`); the rest follow the mixing rule (physics::materials).
    #[serde(rename = "pair", skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<PairEntry>,
}

/// One component of a blend (`[[particles.component]]`). Every key but `name` and
/// `volume_fraction` may be left out: the material keys then take `[particles]`' values; the
/// sizes take `[particles]`' sizes unless the component sets any size key of its own.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    pub name: String,
    /// This component's fraction of the solid volume (the fractions sum to 1).
    pub volume_fraction: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_friction: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_distribution: Option<SizeKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameters: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volume_fractions: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d50: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometric_sd: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_max: Option<f64>,
    /// This component's sizes downhole over as made, on top of `conditions.size_factor`
    /// (its own degradation: Table 2 of the paper degrades coarse grades more than fine).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_factor: Option<f64>,
}

impl Component {
    /// Whether the component gives any size key of its own.
    pub fn sets_sizes(&self) -> bool {
        self.size_distribution.is_some()
            || self.diameter.is_some()
            || self.diameters.is_some()
            || self.volume_fractions.is_some()
            || self.d50.is_some()
            || self.geometric_sd.is_some()
            || self.d_min.is_some()
            || self.d_max.is_some()
    }
}

/// The dissipative properties of one pair (`[[particles.pair]]`): two component names (a
/// component and `"wall"` for its contact with the fracture walls); a key left out follows the
/// mixing rule.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairEntry {
    pub components: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
}

/// The name a pair entry gives the fracture walls.
pub const WALL: &str = "wall";

impl Default for Particles {
    fn default() -> Self {
        Particles {
            density: 2700.0,
            size_distribution: SizeKind::Monodisperse,
            diameter: 0.33e-3,
            diameters: Vec::new(),
            volume_fractions: Vec::new(),
            d50: 0.0,
            geometric_sd: 0.0,
            d_min: 0.0,
            d_max: 0.0,
            size_factor: 1.0,
            youngs_modulus: 70e9,
            poisson_ratio: 0.3,
            restitution: 0.5,
            friction: 0.6,
            wall_friction: 0.6,
            rolling_friction: 0.0,
            sleep: false,
            sleep_speed: 1e-4,
            sleep_time: 1e-3,
            wake_tolerance: 0.05,
            wake_fluid_tolerance: 0.2,
            sleep_near_limit: NearLimit::Awake,
            components: Vec::new(),
            pairs: Vec::new(),
        }
    }
}

impl Particles {
    /// The size distribution the keys give, at the case's temperature (the sizes as made
    /// times `size_factor`).
    /// A blend of several components is the mixture of theirs, each part a component in
    /// order.
    pub fn sizes(&self) -> SizeDistribution {
        match self.components.len() {
            0 => self.sizes_as_made().scaled(self.size_factor),
            1 => self.component(0).sizes(),
            _ => SizeDistribution::Mixture {
                parts: self
                    .components
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (c.volume_fraction, self.component(k).sizes()))
                    .collect(),
            },
        }
    }

    /// Component `k` as particles of one material: its keys over these, with no components.
    pub fn component(&self, k: usize) -> Particles {
        let c = &self.components[k];
        let mut p = Particles {
            components: Vec::new(),
            pairs: Vec::new(),
            ..self.clone()
        };
        let set = |v: &mut f64, o: Option<f64>| {
            if let Some(x) = o {
                *v = x;
            }
        };
        set(&mut p.density, c.density);
        set(&mut p.youngs_modulus, c.youngs_modulus);
        set(&mut p.poisson_ratio, c.poisson_ratio);
        set(&mut p.restitution, c.restitution);
        set(&mut p.friction, c.friction);
        set(&mut p.wall_friction, c.wall_friction);
        set(&mut p.rolling_friction, c.rolling_friction);
        if c.sets_sizes() {
            p.size_distribution = c.size_distribution.unwrap_or(SizeKind::Monodisperse);
            p.diameter = c.diameter.unwrap_or(0.0);
            p.diameters = c.diameters.clone().unwrap_or_default();
            p.volume_fractions = c.volume_fractions.clone().unwrap_or_default();
            p.d50 = c.d50.unwrap_or(0.0);
            p.geometric_sd = c.geometric_sd.unwrap_or(0.0);
            p.d_min = c.d_min.unwrap_or(0.0);
            p.d_max = c.d_max.unwrap_or(0.0);
        }
        p.size_factor = self.size_factor * c.size_factor.unwrap_or(1.0);
        p
    }

    /// Each component as particles of one material; this case alone where it has none.
    pub fn component_views(&self) -> Vec<Particles> {
        if self.components.is_empty() {
            return vec![self.clone()];
        }
        (0..self.components.len())
            .map(|k| self.component(k))
            .collect()
    }

    /// The materials of the particles and the walls and the properties of every pair
    /// (physics::materials): one material as before where there are no components; the
    /// walls of `wall` (Young's modulus, Poisson's ratio) where given, else of `[particles]`'
    /// own material.
    pub fn materials(&self, wall: (Option<f64>, Option<f64>)) -> MaterialTable {
        use crate::physics::materials::{mix, PairProperties};
        let mut t = if self.components.is_empty() {
            MaterialTable::single(
                self.material(),
                self.friction,
                self.wall_friction,
                self.rolling_friction,
            )
        } else {
            let views = self.component_views();
            let n = views.len();
            let listed = |a: &str, b: &str| {
                self.pairs.iter().find(|e| {
                    e.components.len() == 2
                        && ((e.components[0] == a && e.components[1] == b)
                            || (e.components[0] == b && e.components[1] == a))
                })
            };
            let names = self.component_names();
            let mut pairs = Vec::with_capacity(n * n);
            for (a, pa) in views.iter().enumerate() {
                for (b, pb) in views.iter().enumerate() {
                    let e = listed(&names[a], &names[b]);
                    pairs.push(PairProperties {
                        friction: e
                            .and_then(|e| e.friction)
                            .unwrap_or_else(|| mix(pa.friction, pb.friction)),
                        restitution: e
                            .and_then(|e| e.restitution)
                            .unwrap_or_else(|| mix(pa.restitution, pb.restitution)),
                        rolling_friction: e
                            .and_then(|e| e.rolling_friction)
                            .unwrap_or_else(|| mix(pa.rolling_friction, pb.rolling_friction)),
                    });
                }
            }
            let wall_pairs = views
                .iter()
                .enumerate()
                .map(|(a, pa)| {
                    let e = listed(&names[a], WALL);
                    PairProperties {
                        friction: e.and_then(|e| e.friction).unwrap_or(pa.wall_friction),
                        restitution: e.and_then(|e| e.restitution).unwrap_or(pa.restitution),
                        rolling_friction: e
                            .and_then(|e| e.rolling_friction)
                            .unwrap_or(pa.rolling_friction),
                    }
                })
                .collect();
            MaterialTable {
                names,
                materials: views.iter().map(Particles::material).collect(),
                wall: self.material(),
                pairs,
                wall_pairs,
            }
        };
        if let Some(e) = wall.0 {
            t.wall.youngs_modulus = e;
        }
        if let Some(nu) = wall.1 {
            t.wall.poisson_ratio = nu;
        }
        t
    }

    /// What the sizes are: the kind of distribution, or "blend of N components".
    pub fn size_kind(&self) -> String {
        match self.components.len() {
            0 => self.size_distribution.as_str().into(),
            n => format!("blend of {n} components"),
        }
    }

    /// The components' names (`particles` for a case of one material).
    pub fn component_names(&self) -> Vec<String> {
        if self.components.is_empty() {
            return vec!["particles".into()];
        }
        self.components.iter().map(|c| c.name.clone()).collect()
    }

    /// The size distribution as the keys give it (as made, before any degradation).
    pub fn sizes_as_made(&self) -> SizeDistribution {
        match self.size_distribution {
            SizeKind::Monodisperse => SizeDistribution::Monodisperse {
                diameter: self.diameter,
            },
            SizeKind::Discrete => {
                SizeDistribution::discrete(&self.diameters, &self.volume_fractions)
            }
            SizeKind::Lognormal => SizeDistribution::LogNormal {
                d50: self.d50,
                geometric_sd: self.geometric_sd,
                d_min: self.d_min,
                d_max: self.d_max,
            },
        }
    }
    /// The diameter that sets the length scales of a blend (the neighbour skin, the sealing
    /// slices): D50 by volume; the diameter of a monodisperse case.
    pub fn median_diameter(&self) -> f64 {
        self.sizes().volume_percentile(0.5)
    }
    /// The largest diameter: what must fit the fracture and the cells.
    pub fn largest_diameter(&self) -> f64 {
        self.sizes().largest()
    }
    /// The smallest diameter: what sets the DEM step.
    pub fn smallest_diameter(&self) -> f64 {
        self.sizes().smallest()
    }
    /// Half the median diameter (the radius of a monodisperse case).
    pub fn radius(&self) -> f64 {
        0.5 * self.median_diameter()
    }
    /// The key that sets the sizes, for warnings and errors about them: `particles.diameter`,
    /// `particles.diameters` or `particles.d50`.
    pub fn size_key(&self) -> &'static str {
        if !self.components.is_empty() {
            return "particles.component";
        }
        match self.size_distribution {
            SizeKind::Monodisperse => "particles.diameter",
            SizeKind::Discrete => "particles.diameters",
            SizeKind::Lognormal => "particles.d50",
        }
    }
    /// The size keys (in `[particles]`) that the kind of distribution does not use, left out
    /// of a resolved case.
    pub fn unused_size_keys(&self) -> &'static [&'static str] {
        match self.size_distribution {
            SizeKind::Monodisperse => &[
                "size_distribution",
                "diameters",
                "volume_fractions",
                "d50",
                "geometric_sd",
                "d_min",
                "d_max",
            ],
            SizeKind::Discrete => &["diameter", "d50", "geometric_sd", "d_min", "d_max"],
            SizeKind::Lognormal => &["diameter", "diameters", "volume_fractions"],
        }
    }
    /// The key that sets the largest diameter (`particles.d_max` for a log-normal).
    pub fn largest_key(&self) -> &'static str {
        if !self.components.is_empty() {
            return "particles.component";
        }
        match self.size_distribution {
            SizeKind::Lognormal => "particles.d_max",
            _ => self.size_key(),
        }
    }
    /// The key that sets the smallest diameter (`particles.d_min` for a log-normal).
    pub fn smallest_key(&self) -> &'static str {
        if !self.components.is_empty() {
            return "particles.component";
        }
        match self.size_distribution {
            SizeKind::Lognormal => "particles.d_min",
            _ => self.size_key(),
        }
    }
    /// The Sauter mean diameter d32 (Ergun's diameter of a mixture), m.
    pub fn sauter_diameter(&self) -> f64 {
        self.sizes().sauter_diameter()
    }
    /// The mean volume of one particle, m3 (pi d^3 / 6 for one size).
    pub fn volume(&self) -> f64 {
        self.sizes().mean_particle_volume()
    }
    pub fn material(&self) -> crate::physics::contact::Material {
        crate::physics::contact::Material {
            youngs_modulus: self.youngs_modulus,
            poisson_ratio: self.poisson_ratio,
            restitution: self.restitution,
            density: self.density,
        }
    }
}

/// The slurry: particle volume concentration c = V_p / (V_p + V_f).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Injection {
    /// Particle volume concentration c, 0 <= c < 1. 0 is a single-phase run.
    pub concentration: f64,
    /// Seed of the random insertion positions.
    pub seed: u64,
}

/// The largest `injection.concentration` the coupler's insertion delivers (see
/// tests/case_insertion_bound.rs).
pub const MAX_CONCENTRATION: f64 = 0.2;

impl Default for Injection {
    fn default() -> Self {
        Injection {
            concentration: 0.1,
            seed: 1,
        }
    }
}

/// The DEM step: automatic (the default) or an explicit value in seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum DemStep {
    /// `"auto"`.
    Auto(AutoTag),
    /// An explicit step, s.
    Fixed(f64),
}

/// The literal string `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutoTag {
    Auto,
}

impl Default for DemStep {
    fn default() -> Self {
        DemStep::Auto(AutoTag::Auto)
    }
}

// By hand rather than untagged: serde's untagged error ("data did not match any variant of
// untagged enum DemStep") says nothing a user can act on.
impl<'de> Deserialize<'de> for DemStep {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = DemStep;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"auto\" or a step in seconds (a number such as 1e-7)")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<DemStep, E> {
                if v == "auto" {
                    Ok(DemStep::default())
                } else {
                    Err(E::custom(format!(
                        "\"{v}\" is not a DEM step: give \"auto\" or a step in seconds (a number such as 1e-7)"
                    )))
                }
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<DemStep, E> {
                Ok(DemStep::Fixed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<DemStep, E> {
                Ok(DemStep::Fixed(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<DemStep, E> {
                Ok(DemStep::Fixed(v as f64))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// Time stepping and the end of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Time {
    /// CFD step, s. Coupling happens every CFD step.
    pub cfd_step: f64,
    /// DEM step: "auto" or seconds.
    pub dem_step: DemStep,
    /// Upper bound of the automatic DEM step, s (the paper's 1e-7 s).
    pub dem_step_max: f64,
    /// Largest automatic DEM step as a fraction of the Rayleigh time.
    pub rayleigh_fraction: f64,
    /// End of the run: fracture volumes of slurry injected.
    pub fracture_volumes: f64,
}

/// Default fraction of the Rayleigh time for the automatic DEM step. Chosen from the collision
/// tests (tests/dem_collisions.rs, `step_size_study`, worst case over the contact's start
/// within a step): at 0.2 the head-on restitution (e = 0.5) stays within 1.7 % and the
/// contact time within 1.2 % of Hertz at 1 m/s, pair and wall; at 0.25 the restitution error
/// reaches 2.4 %, at 0.35 2.7 %, and at the paper's 1e-7 s (0.56) 5.9 %. Elastic impacts
/// (e = 1) stay within 0.8 % at any of these steps: the error is the damping's.
pub const DEFAULT_RAYLEIGH_FRACTION: f64 = 0.2;

impl Default for Time {
    fn default() -> Self {
        Time {
            cfd_step: 1e-5,
            dem_step: DemStep::default(),
            dem_step_max: 1e-7,
            rayleigh_fraction: DEFAULT_RAYLEIGH_FRACTION,
            fracture_volumes: 10.0,
        }
    }
}

/// A pressure test after the injection (docs/case-files.md): the inlet switches to clean
/// fluid at a pressure rising at `ramp` until the seal fails (src/run/pressure_test.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PressureTest {
    /// Run the test once the case's fracture volumes are injected.
    pub enabled: bool,
    /// Rise of the inlet pressure, Pa/s.
    pub ramp: f64,
    /// The seal has failed once its hydraulic resistance (pressure difference over inflow,
    /// mean over `window`) falls under this fraction of its value at the start of the test.
    pub resistance_fraction: f64,
    /// Averaging window of the resistance, s.
    pub window: f64,
    /// The test ends with the seal holding at this inlet pressure, Pa.
    pub max_pressure: f64,
}

impl Default for PressureTest {
    fn default() -> Self {
        PressureTest {
            enabled: false,
            ramp: 1e9,
            resistance_fraction: 0.5,
            window: 2e-4,
            max_pressure: 1e8,
        }
    }
}

/// Void-fraction model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VoidFractionModel {
    /// Each particle's whole volume goes to the cell holding its centre.
    Centre,
    /// The volume is divided among satellite points over the sphere.
    Divided,
}

/// Where a particle takes the fluid's values from, and where its drag reaction goes
/// (`coupling::exchange`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FluidAtParticle {
    /// The cells its volume lies in, weighted by the void-fraction model's shares.
    #[default]
    Cell,
    /// Interpolated to its centre, bilinear in x and z between the cell centres; the drag
    /// reaction spread with the same weights.
    Interpolated,
}

/// Settings of the coupler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Coupling {
    pub void_fraction: VoidFractionModel,
    /// Lower clamp of the void fraction.
    pub min_void_fraction: f64,
    /// Drag law: "difelice" (the paper's) or "gidaspow" (Ergun / Wen & Yu).
    pub drag_law: crate::physics::drag::DragLaw,
    /// Correct the fluid velocity at a particle for the particle's own disturbance of its cell
    /// (the undisturbed-velocity estimate of `coupling::exchange`). Meant for dilute flows such
    /// as single-particle settling; off by default.
    pub undisturbed_velocity: bool,
    /// "cell" (default) or "interpolated": the fluid velocity, void fraction, pressure
    /// gradient and viscous force a particle sees, and the cells its drag reaction goes to.
    pub fluid_at_particle: FluidAtParticle,
}

impl Default for Coupling {
    fn default() -> Self {
        Coupling {
            void_fraction: VoidFractionModel::Divided,
            min_void_fraction: 0.1,
            drag_law: crate::physics::drag::DragLaw::DiFelice,
            undisturbed_velocity: false,
            fluid_at_particle: FluidAtParticle::Cell,
        }
    }
}

/// `[sealing]`: the thresholds of the sealing definitions (see `analysis::sealing`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SealingCriteria {
    /// A particle is slow below this fraction of the inlet velocity.
    pub immobile_speed_fraction: f64,
    /// ... and immobile after staying slow this long, s.
    pub immobile_hold_time: f64,
    /// Fraction of every z-band of a slice that immobile particles must cover to close it.
    pub closed_coverage: f64,
    /// Sealed needs the final pressure difference above this multiple of the single-phase one.
    pub pressure_rise_factor: f64,
}

impl Default for SealingCriteria {
    fn default() -> Self {
        SealingCriteria {
            immobile_speed_fraction: 0.02,
            immobile_hold_time: 2e-4,
            closed_coverage: 0.7,
            pressure_rise_factor: 2.0,
        }
    }
}

/// `[output]`: what a run writes, and how often.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Interval between time-series rows (and sealing samples), s of simulated time.
    pub sample_interval: f64,
    /// Interval between VTK snapshots, s; 0 = only the first and last.
    pub vtk_interval: f64,
    /// Number of side views in the figure (evenly spaced in time, the last at the end).
    pub side_views: usize,
    /// Interval between full field outputs of an external fluid solver (the OpenFOAM case's
    /// writeInterval), s. The exchanged fields are written every step regardless.
    pub field_interval: f64,
    /// Wall-clock seconds between checkpoints of a run (`run --resume` continues from the
    /// last); 0 = only when stopped by a signal. It changes no result.
    pub checkpoint_interval: f64,
    /// What colours the particles of side-view.svg: `speed` (the paper's figures) or
    /// `component` (a blend's components, one colour each). Written only when not `speed`.
    #[serde(skip_serializing_if = "ViewColour::is_speed")]
    pub side_view_colour: ViewColour,
}

/// What sleeping does with a calm particle whose contact is near its Coulomb limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NearLimit {
    /// It stays awake (a contact near the limit stays live).
    #[default]
    Awake,
    /// It sleeps, with its wake tolerances narrowed to the margin left to the limit.
    Margin,
}

impl NearLimit {
    pub fn is_awake(&self) -> bool {
        *self == NearLimit::Awake
    }
}

/// The colour of the side view's particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ViewColour {
    #[default]
    Speed,
    Component,
}

impl ViewColour {
    pub fn is_speed(&self) -> bool {
        *self == ViewColour::Speed
    }
}

impl Default for Output {
    fn default() -> Self {
        Output {
            sample_interval: 5e-5,
            vtk_interval: 0.01,
            side_views: 4,
            field_interval: 0.01,
            checkpoint_interval: 600.0,
            side_view_colour: ViewColour::Speed,
        }
    }
}

/// `[external]`: how fracseal watches the external programs (OpenFOAM, LIGGGHTS).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct External {
    /// Longest wait, in seconds, for an answer from an external process: OpenFOAM's start-up
    /// and each of its answers, LIGGGHTS's start-up and each read of its coupling pipes. A
    /// LIGGGHTS run may take this plus a per-particle-step allowance. A process that does not
    /// answer in time is stopped and the run ends with an error (results marked partial).
    pub timeout_s: f64,
    /// MPI ranks of LIGGGHTS (`$FRACSEAL_MPIRUN -n N liggghts`, mpirun by default; rank 0 on
    /// this machine: the exchange goes through named pipes here); 1 runs it without MPI.
    pub liggghts_processes: usize,
    /// MPI ranks of the OpenFOAM solver: more than 1 decomposes the case (`decomposePar`,
    /// method `simple`) and runs `$FRACSEAL_MPIRUN -n N fracsealFoam -parallel`, with the coupling
    /// fields written and read per processor (src/fluid/openfoam/mod.rs); 1 runs it serial.
    pub openfoam_processes: usize,
}

impl Default for External {
    fn default() -> Self {
        External {
            timeout_s: 60.0,
            liggghts_processes: 1,
            openfoam_processes: 1,
        }
    }
}
