//! Optimising the links of an arm together: maximise the lowest first frequency over a set
//! of configurations (and payloads: every configuration with every payload is a case) at
//! the arm's mass, or find the lightest arm whose first frequency stays above a floor in
//! every case, for planar arms ([`Arm`]) and spatial ones ([`SpatialArm`]) alike
//! through [`DesignableArm`].
//!
//! Variables are ratios v_e of every element of every link to the reference arm's, in
//! which the mass Σ m_e v_e is linear: area ratios A_e/A_ref,e for a planar arm's sections,
//! section scales s_e/s_ref,e for a spatial arm's similar sections. The worst case is written in the bound
//! form: maximise β subject to β ≤ f₁(c)/s and β ≤ f₂(c)/s in every configuration c (s the
//! reference arm's lowest f₁), so the objective stays smooth where the worst configuration
//! changes or two modes meet. Frequency gradients are the element sums
//! ∂λ/∂x_e = φ_eᵀ(∂K_e/∂x_e − λ ∂M_e/∂x_e)φ_e over the frame elements.

use super::spatial::{SpatialArm, SpatialLink};
use super::{Arm, ArmSystem, StaticLoad};
use crate::error::{Error, Result};
use crate::fem::{Link, Payload};
use crate::optim::{ConstraintKind, Gradients, NlpProblem, Values};
use rayon::prelude::*;

/// λ₁ and λ₂ of one configuration, each with its gradient over the ratios.
type ModePair = [(f64, Vec<f64>); 2];

/// The design variables of an arm: per element, its mass at ratio 1 and its bounds.
#[derive(Clone, Debug)]
pub struct DesignLayout {
    pub mass_per_ratio: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// What the worst-case design problem needs of an arm model.
pub trait DesignableArm: Clone + Send + Sync {
    /// The problem file's table of this kind of arm (`arm`, `spatial_arm`), for the
    /// fields that errors name.
    const FILE_SECTION: &'static str;
    /// The layout for bounds `lower_ratio` … `upper_ratio` on every element's linear size,
    /// as multiples of this (the reference) arm's.
    fn design_layout(&self, lower_ratio: f64, upper_ratio: f64) -> Result<DesignLayout>;
    /// The arm at ratios v to this (the reference) arm.
    fn at_ratios(&self, v: &[f64]) -> Result<Self>;
    fn payload(&self) -> Payload;
    fn with_payload(&self, payload: Payload) -> Self;
    /// The mass of the links the design sizes (rigid links excluded), kg.
    fn mass_kg(&self) -> f64;
    /// From one assembly at `angles_rad`: the lowest `count` eigenvalues (none for 0),
    /// each with its gradient over the ratios to `reference`, and under the load of
    /// `statics` what it asks for: the static tip deflection δ = cᵀu (K u = f, c the tip's
    /// direction of measurement) with its gradient ∂δ/∂x_e = w_eᵀ(∂M_e/∂x_e a_e −
    /// ∂K_e/∂x_e u_e), K w = c (the mass term from gravity's self-weight), and the KS
    /// stress with its gradient (see [`super::stress`], [`super::spatial_stress`]).
    fn case_responses(
        &self,
        reference: &Self,
        angles_rad: &[f64],
        count: usize,
        statics: Option<&StaticRequest>,
    ) -> Result<CaseResponses>;

    /// The Hessians over the ratios to `reference` of the eigenvalues `modes` (each λ with
    /// its M-normalised mode, from [`Self::case_responses`] at `angles_rad`; see
    /// [`super::hessian`]); `None` where this model has no Hessians (by default), and the
    /// SQP learns the curvature instead.
    fn eigen_hessians(
        &self,
        _reference: &Self,
        _angles_rad: &[f64],
        _modes: &[(f64, &[f64])],
    ) -> Result<Option<Vec<nalgebra::DMatrix<f64>>>> {
        Ok(None)
    }

    /// Whether [`Self::eigen_hessians`] has Hessians for this arm (none by default).
    fn has_eigen_hessians(&self) -> bool {
        false
    }

    /// The lowest `count` eigenvalues with their gradients (see [`Self::case_responses`]).
    fn eigenpairs(
        &self,
        reference: &Self,
        angles_rad: &[f64],
        count: usize,
    ) -> Result<Vec<(f64, Vec<f64>)>> {
        Ok(self
            .case_responses(reference, angles_rad, count, None)?
            .eigenpairs)
    }

    /// The static tip deflection under `load` with its gradient (see
    /// [`Self::case_responses`]).
    fn tip_deflection(
        &self,
        reference: &Self,
        angles_rad: &[f64],
        load: &StaticLoad,
    ) -> Result<(f64, Vec<f64>)> {
        let request = StaticRequest {
            load: load.clone(),
            deflection: true,
            stress: None,
        };
        let r = self.case_responses(reference, angles_rad, 0, Some(&request))?;
        Ok(r.deflection.expect("a deflection was asked for"))
    }
}

/// What a case's static analysis is asked for: under `load`, the tip deflection and the
/// stress, each with its gradient.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticRequest {
    pub load: StaticLoad,
    pub deflection: bool,
    pub stress: Option<StressAggregate>,
}

/// How the stresses of a case are aggregated: σ_KS of parameter ρ over s_j = σ_j/σ_ref.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StressAggregate {
    pub ks_parameter: f64,
    pub reference_pa: f64,
}

/// One case's responses over the design ratios.
#[derive(Clone, Debug, Default)]
pub struct CaseResponses {
    /// Eigenvalues with their gradients.
    pub eigenpairs: Vec<(f64, Vec<f64>)>,
    /// Their M-normalised modes in the model's nodal DOFs (for the Hessians).
    pub shapes: Vec<Vec<f64>>,
    /// The static tip deflection (m) with its gradient, where asked for.
    pub deflection: Option<(f64, Vec<f64>)>,
    /// The stress, where asked for.
    pub stress: Option<CaseStress>,
}

/// σ_KS (Pa) with its gradient over the design ratios, and the exact largest stress.
#[derive(Clone, Debug)]
pub struct CaseStress {
    pub ks_pa: f64,
    pub maximum_pa: f64,
    pub gradient: Vec<f64>,
}

impl CaseStress {
    /// A stress whose gradient is over the design values x, with the gradient taken to
    /// the ratios v by dx_e/dv_e.
    fn over_ratios(s: super::stress::ArmStress, dx_dv: &[f64]) -> CaseStress {
        CaseStress {
            ks_pa: s.ks_pa,
            maximum_pa: s.maximum_pa,
            gradient: chain(&s.gradient, dx_dv),
        }
    }
}

/// The arm design problem.
pub struct ArmDesignProblem<A: DesignableArm = Arm> {
    reference: A,
    configurations: Vec<Vec<f64>>,
    /// The payloads every configuration is analysed with (the arm's own by default).
    payloads: Vec<Payload>,
    element_mass_per_ratio: Vec<f64>,
    reference_mass: f64,
    mass_factor: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
    scale: f64,
    /// With a floor ω_min (rad/s), the problem is the lightest arm whose lowest two
    /// frequencies stay above it in every case, instead of the highest worst f1 at the
    /// mass budget.
    frequency_floor: Option<f64>,
    /// The static load (tip force and gravity, base frame) of the static limits: one for
    /// both.
    static_load: Option<StaticLoad>,
    /// A static tip deflection limit in every case: the largest deflection along the
    /// load (m).
    max_deflection_m: Option<f64>,
    /// A stress limit in every case: the largest stress (Pa) and the KS parameter (σ_ref
    /// is the limit).
    stress_limit: Option<(f64, f64)>,
    /// The last analysed ratios and, per case, λ₁ and λ₂ with their gradients over the
    /// ratios, and the tip deflection with its gradient where a limit is set.
    analysed: Option<Analysis>,
}

/// The cases analysed at one design.
struct Analysis {
    at: Vec<f64>,
    modes: Vec<ModePair>,
    /// Per case, the M-normalised modes of λ₁ and λ₂.
    shapes: Vec<Vec<Vec<f64>>>,
    deflections: Vec<(f64, Vec<f64>)>,
    stresses: Vec<CaseStress>,
}

impl<A: DesignableArm> ArmDesignProblem<A> {
    /// `lower_ratio` and `upper_ratio` bound every element's linear size as multiples of
    /// the reference arm's.
    pub fn new(
        reference: A,
        configurations: Vec<Vec<f64>>,
        mass_factor: f64,
        lower_ratio: f64,
        upper_ratio: f64,
    ) -> Result<Self> {
        if configurations.is_empty() {
            return Err(Error::invalid(
                format!("{}.optimise.configurations_deg", A::FILE_SECTION),
                "must list at least one configuration",
            ));
        }
        if !(lower_ratio > 0.0
            && lower_ratio <= 1.0
            && upper_ratio >= 1.0
            && upper_ratio.is_finite())
        {
            return Err(Error::invalid(
                format!("{}.optimise.lower_bound_ratio", A::FILE_SECTION),
                format!("bounds {lower_ratio} … {upper_ratio} must hold the reference design"),
            ));
        }
        let layout = reference.design_layout(lower_ratio, upper_ratio)?;
        let reference_mass: f64 = layout.mass_per_ratio.iter().sum();
        // The budget must be reachable within the bounds: the mass is linear in the
        // ratios, so its range is that of the all-lower and all-upper designs.
        let at = |v: &[f64]| -> f64 {
            v.iter()
                .zip(&layout.mass_per_ratio)
                .map(|(a, b)| a * b)
                .sum()
        };
        let (lightest, heaviest) = (at(&layout.lower), at(&layout.upper));
        let budget = mass_factor * reference_mass;
        if !(mass_factor.is_finite() && mass_factor > 0.0)
            || budget > heaviest * (1.0 + 1e-12)
            || budget < lightest * (1.0 - 1e-12)
        {
            return Err(Error::invalid(
                format!("{}.optimise.mass_factor", A::FILE_SECTION),
                format!(
                    "{mass_factor} × the arm's {reference_mass:.6} kg cannot be reached within \
                     the size bounds, which allow {:.4} … {:.4} × ({lightest:.6} … \
                     {heaviest:.6} kg): give a factor in that range or widen the bounds",
                    lightest / reference_mass,
                    heaviest / reference_mass
                ),
            ));
        }
        let payloads = vec![reference.payload()];
        let mut problem = ArmDesignProblem {
            reference,
            payloads,
            configurations,
            element_mass_per_ratio: layout.mass_per_ratio,
            reference_mass,
            mass_factor,
            lower: layout.lower,
            upper: layout.upper,
            scale: 1.0,
            frequency_floor: None,
            static_load: None,
            max_deflection_m: None,
            stress_limit: None,
            analysed: None,
        };
        problem.set_scale()?;
        Ok(problem)
    }

    /// The lightest arm whose f1 (and f2) stay at or above `f1_min_hz` in every case:
    /// minimise Σ m_e v_e subject to 1 − √λ_k(c)/ω_min ≤ 0 (k = 1, 2), from the reference
    /// design. The mass budget no longer applies.
    pub fn with_frequency_floor(mut self, f1_min_hz: f64) -> Result<Self> {
        if !(f1_min_hz.is_finite() && f1_min_hz > 0.0) {
            return Err(Error::invalid(
                format!("{}.optimise.min_f1_hz", A::FILE_SECTION),
                format!("must be positive and finite, got {f1_min_hz}"),
            ));
        }
        self.frequency_floor = Some(2.0 * std::f64::consts::PI * f1_min_hz);
        Ok(self)
    }

    /// Keep the static tip deflection under `load` (a tip force and gravity, in the base
    /// frame: two components for a planar arm, three for a spatial one) at or below
    /// `max_m` in every case: rows δ(c)/δ_max − 1 ≤ 0. Every hub and joint must be sprung
    /// (a free one has no static equilibrium).
    pub fn with_deflection_limit(mut self, load: StaticLoad, max_m: f64) -> Result<Self> {
        if !(max_m.is_finite() && max_m > 0.0) {
            return Err(Error::invalid(
                format!("{}.optimise.max_tip_deflection_m", A::FILE_SECTION),
                format!("must be positive and finite, got {max_m}"),
            ));
        }
        self.check_one_load(&load, "max_tip_deflection_m")?;
        let straight = vec![0.0; self.configurations[0].len()];
        self.reference
            .tip_deflection(&self.reference, &straight, &load)
            .map_err(|e| match e {
                Error::Singular { reason } => Error::invalid(
                    format!("{}.optimise.max_tip_deflection_m", A::FILE_SECTION),
                    format!("cannot be kept: {reason}"),
                ),
                other => other,
            })?;
        self.static_load = Some(load);
        self.max_deflection_m = Some(max_m);
        self.analysed = None;
        Ok(self)
    }

    /// The static limits share one load: refuse another under `field`.
    fn check_one_load(&self, load: &StaticLoad, field: &str) -> Result<()> {
        if self.static_load.as_ref().is_some_and(|l| l != load) {
            return Err(Error::invalid(
                format!("{}.optimise.{field}", A::FILE_SECTION),
                "a stress limit and a deflection limit share one static load",
            ));
        }
        Ok(())
    }

    /// Keep the largest stress in the links under `load` at or below `max_pa` in every
    /// case: rows σ_KS(c)/σ_max − 1 ≤ 0, σ_KS of KS parameter `ks_parameter` over the
    /// fibre stresses relative to the limit (an upper bound within σ_max ln(8n)/ρ of the
    /// largest, n the design elements). Planar arms; with a deflection limit, the same load.
    pub fn with_stress_limit(
        mut self,
        load: StaticLoad,
        max_pa: f64,
        ks_parameter: f64,
    ) -> Result<Self> {
        let field = |name: &str| format!("{}.optimise.{name}", A::FILE_SECTION);
        if !(max_pa.is_finite() && max_pa > 0.0) {
            return Err(Error::invalid(
                field("max_stress_pa"),
                format!("must be positive and finite, got {max_pa}"),
            ));
        }
        if !(ks_parameter.is_finite() && (1.0..=1e4).contains(&ks_parameter)) {
            return Err(Error::invalid(
                field("stress_ks_parameter"),
                format!("must lie in 1 … 1e4, got {ks_parameter}"),
            ));
        }
        self.check_one_load(&load, "max_stress_pa")?;
        let request = StaticRequest {
            load: load.clone(),
            deflection: false,
            stress: Some(StressAggregate {
                ks_parameter,
                reference_pa: max_pa,
            }),
        };
        let straight = vec![0.0; self.configurations[0].len()];
        self.reference
            .case_responses(&self.reference, &straight, 0, Some(&request))
            .map_err(|e| match e {
                Error::Singular { reason } => {
                    Error::invalid(field("max_stress_pa"), format!("cannot be kept: {reason}"))
                }
                other => other,
            })?;
        self.static_load = Some(load);
        self.stress_limit = Some((max_pa, ks_parameter));
        self.analysed = None;
        Ok(self)
    }

    /// The largest stress (exact, Pa) of every case at v, in the order of
    /// [`ArmDesignProblem::case_list`], where a stress limit is set.
    pub fn case_stresses_pa(&mut self, v: &[f64]) -> Result<Option<Vec<f64>>> {
        if self.stress_limit.is_none() {
            return Ok(None);
        }
        self.analyse(v)?;
        let a = self.analysed.as_ref().expect("analysed");
        Ok(Some(a.stresses.iter().map(|s| s.maximum_pa).collect()))
    }

    /// The largest stress over the cases at v (Pa), where a stress limit is set.
    pub fn worst_stress_pa(&mut self, v: &[f64]) -> Result<Option<f64>> {
        Ok(self
            .case_stresses_pa(v)?
            .map(|d| d.into_iter().fold(f64::NEG_INFINITY, f64::max)))
    }

    /// What every case's static analysis is asked for (None: no static limit).
    fn static_request(&self) -> Option<StaticRequest> {
        Some(StaticRequest {
            load: self.static_load.clone()?,
            deflection: self.max_deflection_m.is_some(),
            stress: self
                .stress_limit
                .map(|(max_pa, ks_parameter)| StressAggregate {
                    ks_parameter,
                    reference_pa: max_pa,
                }),
        })
    }

    /// The static rows of the analysed design, deflection rows δ(c)/δ_max − 1 then stress
    /// rows σ_KS(c)/σ_max − 1: each value with its gradient over the ratios and the
    /// limit it is divided by.
    fn static_rows(&self) -> Vec<(f64, &[f64], f64)> {
        let a = self.analysed.as_ref().expect("analysed");
        let mut rows = Vec::new();
        if let Some(max) = self.max_deflection_m {
            rows.extend(
                a.deflections
                    .iter()
                    .map(|(d, g)| (d / max - 1.0, &g[..], max)),
            );
        }
        if let Some((max, _)) = self.stress_limit {
            rows.extend(
                a.stresses
                    .iter()
                    .map(|s| (s.ks_pa / max - 1.0, &s.gradient[..], max)),
            );
        }
        rows
    }

    /// The largest static tip deflection over the cases at v (m), where a limit is set.
    pub fn worst_tip_deflection_m(&mut self, v: &[f64]) -> Result<Option<f64>> {
        Ok(self
            .case_tip_deflections_m(v)?
            .map(|d| d.into_iter().fold(f64::NEG_INFINITY, f64::max)))
    }

    /// The static tip deflection of every case at v (m), in the order of
    /// [`ArmDesignProblem::case_list`], where a limit is set.
    pub fn case_tip_deflections_m(&mut self, v: &[f64]) -> Result<Option<Vec<f64>>> {
        if self.max_deflection_m.is_none() {
            return Ok(None);
        }
        self.analyse(v)?;
        let a = self.analysed.as_ref().expect("analysed");
        Ok(Some(a.deflections.iter().map(|d| d.0).collect()))
    }

    /// The cases (joint angles in rad, payload mass in kg): every configuration with every
    /// payload, in the order of the constraint rows.
    pub fn case_list(&self) -> Vec<(Vec<f64>, f64)> {
        self.cases()
            .into_iter()
            .map(|(c, p)| (c.clone(), p.mass_kg))
            .collect()
    }

    /// The design's mass at ratios v, kg.
    pub fn mass_kg(&self, v: &[f64]) -> f64 {
        v.iter()
            .zip(&self.element_mass_per_ratio)
            .map(|(a, b)| a * b)
            .sum()
    }

    /// The same problem over every configuration with each of `payloads`.
    pub fn with_payloads(mut self, payloads: Vec<Payload>) -> Result<Self> {
        if payloads.is_empty() {
            return Err(Error::invalid(
                format!("{}.optimise.payloads_kg", A::FILE_SECTION),
                "must list at least one payload",
            ));
        }
        self.payloads = payloads;
        self.analysed = None;
        self.set_scale()?;
        Ok(self)
    }

    /// s: the reference arm's lowest ω₁ over the cases.
    fn set_scale(&mut self) -> Result<()> {
        let ones = vec![1.0; self.n_design()];
        self.analyse(&ones)?;
        let modes = &self.analysed.as_ref().expect("analysed").modes;
        self.scale = modes
            .iter()
            .map(|m| m[0].0.sqrt())
            .fold(f64::INFINITY, f64::min);
        Ok(())
    }

    /// The cases: every configuration with every payload.
    fn cases(&self) -> Vec<(&Vec<f64>, Payload)> {
        self.configurations
            .iter()
            .flat_map(|c| self.payloads.iter().map(move |p| (c, *p)))
            .collect()
    }

    /// The number of design ratios (the variables but β).
    pub fn n_design(&self) -> usize {
        self.element_mass_per_ratio.len()
    }

    /// The arm at ratios v.
    pub fn arm_at(&self, v: &[f64]) -> Result<A> {
        self.reference.at_ratios(v)
    }

    fn analyse(&mut self, v: &[f64]) -> Result<()> {
        if self.analysed.as_ref().is_some_and(|a| a.at == v) {
            return Ok(());
        }
        let arm = self.arm_at(v)?;
        let reference = &self.reference;
        let request = self.static_request();
        let cases: Vec<CaseResponses> = self
            .cases()
            .par_iter()
            .map(|(c, payload)| {
                arm.with_payload(*payload)
                    .case_responses(reference, c, 2, request.as_ref())
            })
            .collect::<Result<_>>()?;
        let mut analysis = Analysis {
            at: v.to_vec(),
            modes: Vec::with_capacity(cases.len()),
            shapes: Vec::with_capacity(cases.len()),
            deflections: Vec::new(),
            stresses: Vec::new(),
        };
        for mut case in cases {
            let second = case.eigenpairs.pop().expect("two modes");
            let first = case.eigenpairs.pop().expect("two modes");
            analysis.modes.push([first, second]);
            analysis.shapes.push(case.shapes);
            analysis.deflections.extend(case.deflection);
            analysis.stresses.extend(case.stress);
        }
        self.analysed = Some(analysis);
        Ok(())
    }

    /// The lowest first frequency (Hz) over the cases at v.
    pub fn worst_f1_hz(&mut self, v: &[f64]) -> Result<f64> {
        self.analyse(v)?;
        let modes = &self.analysed.as_ref().expect("analysed").modes;
        Ok(modes
            .iter()
            .map(|m| m[0].0.sqrt() / (2.0 * std::f64::consts::PI))
            .fold(f64::INFINITY, f64::min))
    }

    /// A feasible start: the reference design (v = 1, the mass at factor 1) scaled to the
    /// budget, then β at its tightest.
    pub fn start_point(&mut self) -> Result<Vec<f64>> {
        let v = if self.frequency_floor.is_some() {
            vec![1.0; self.n_design()]
        } else {
            vec![self.mass_factor; self.n_design()]
        };
        self.start_from(&v)
    }

    /// The start the ratios `v` give: projected onto the bounds, scaled to the mass budget
    /// (where the program has one; bounds kept), then β at its tightest.
    pub fn start_from(&mut self, v: &[f64]) -> Result<Vec<f64>> {
        if v.len() != self.n_design() || v.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(Error::invalid(
                "design",
                format!(
                    "a start needs {} positive finite ratios, got {} ({:?}…)",
                    self.n_design(),
                    v.len(),
                    &v[..v.len().min(3)]
                ),
            ));
        }
        let mut v: Vec<f64> = (0..self.n_design())
            .map(|e| v[e].clamp(self.lower[e], self.upper[e]))
            .collect();
        if self.frequency_floor.is_some() {
            return Ok(v);
        }
        for _ in 0..60 {
            let m: f64 = v
                .iter()
                .zip(&self.element_mass_per_ratio)
                .map(|(a, b)| a * b)
                .sum();
            let budget = self.mass_factor * self.reference_mass;
            if (m - budget).abs() <= 1e-14 * budget {
                break;
            }
            for (e, x) in v.iter_mut().enumerate() {
                *x = (*x * budget / m).clamp(self.lower[e], self.upper[e]);
            }
        }
        self.analyse(&v)?;
        let modes = &self.analysed.as_ref().expect("analysed").modes;
        let beta = modes
            .iter()
            .flat_map(|m| [m[0].0.sqrt(), m[1].0.sqrt()])
            .fold(f64::INFINITY, f64::min)
            / self.scale;
        v.push(beta);
        Ok(v)
    }
}

impl<A: DesignableArm> NlpProblem for ArmDesignProblem<A> {
    fn dimension(&self) -> usize {
        self.n_design() + usize::from(self.frequency_floor.is_none())
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = self.lower.clone();
        let mut hi = self.upper.clone();
        if self.frequency_floor.is_none() {
            lo.push(0.0);
            hi.push(1e3);
        }
        (lo, hi)
    }

    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        let mut k = Vec::new();
        if self.frequency_floor.is_none() {
            k.push(ConstraintKind::Equality);
        }
        let cases = self.configurations.len() * self.payloads.len();
        let per_case = 2
            + usize::from(self.max_deflection_m.is_some())
            + usize::from(self.stress_limit.is_some());
        k.extend(std::iter::repeat_n(
            ConstraintKind::Inequality,
            per_case * cases,
        ));
        k
    }

    fn linear_variables(&self) -> Vec<bool> {
        let mut v = vec![false; self.n_design()];
        if self.frequency_floor.is_none() {
            v.push(true);
        }
        v
    }

    fn sqrt_variables(&self) -> Vec<bool> {
        let mut v = vec![true; self.n_design()];
        if self.frequency_floor.is_none() {
            v.push(false);
        }
        v
    }

    /// Minimise −β; the mass row, then β − √λ_k(c)/s ≤ 0 (scaled ω; f = ω/2π). With a
    /// frequency floor: minimise the mass over the reference mass subject to
    /// 1 − √λ_k(c)/ω_min ≤ 0. The static rows last (see [`Self::static_rows`]).
    fn values(&mut self, x: &[f64]) -> Result<Values> {
        let n = self.n_design();
        self.analyse(&x[..n])?;
        let static_rows: Vec<f64> = self.static_rows().iter().map(|r| r.0).collect();
        if let Some(floor) = self.frequency_floor {
            let modes = &self.analysed.as_ref().expect("analysed").modes;
            let mut constraints: Vec<f64> = modes
                .iter()
                .flat_map(|m| m.iter().map(|(l, _)| 1.0 - l.max(0.0).sqrt() / floor))
                .collect();
            constraints.extend(static_rows);
            return Ok(Values {
                objective: self.mass_kg(&x[..n]) / self.reference_mass,
                constraints,
            });
        }
        let mass = self.mass_kg(&x[..n]);
        let mut constraints =
            vec![(mass - self.mass_factor * self.reference_mass) / self.reference_mass];
        let modes = &self.analysed.as_ref().expect("analysed").modes;
        for m in modes {
            for (lambda, _) in m {
                constraints.push(x[n] - lambda.max(0.0).sqrt() / self.scale);
            }
        }
        constraints.extend(static_rows);
        Ok(Values {
            objective: -x[n],
            constraints,
        })
    }

    fn gradients(&mut self, x: &[f64]) -> Result<Gradients> {
        let n = self.n_design();
        self.analyse(&x[..n])?;
        // ∂(r/r_max − 1)/∂v of the static rows, with a zero for β where the problem has it.
        let with_beta = self.frequency_floor.is_none();
        let static_rows: Vec<Vec<f64>> = self
            .static_rows()
            .iter()
            .map(|(_, g, max)| {
                let mut row: Vec<f64> = g.iter().map(|v| v / max).collect();
                if with_beta {
                    row.push(0.0);
                }
                row
            })
            .collect();
        if let Some(floor) = self.frequency_floor {
            let modes = &self.analysed.as_ref().expect("analysed").modes;
            let mut jacobian: Vec<Vec<f64>> = modes
                .iter()
                .flat_map(|m| {
                    // ∂(1 − √λ/ω_min)/∂v = −∂λ/∂v / (2 √λ ω_min).
                    m.iter().map(|(l, g)| {
                        let d = 0.5 / (l.sqrt() * floor);
                        g.iter().map(|v| -v * d).collect()
                    })
                })
                .collect();
            jacobian.extend(static_rows);
            return Ok(Gradients {
                objective: self
                    .element_mass_per_ratio
                    .iter()
                    .map(|m| m / self.reference_mass)
                    .collect(),
                jacobian,
            });
        }
        let mut mass_row: Vec<f64> = self
            .element_mass_per_ratio
            .iter()
            .map(|m| m / self.reference_mass)
            .collect();
        mass_row.push(0.0);
        let mut jacobian = vec![mass_row];
        let modes = &self.analysed.as_ref().expect("analysed").modes;
        for m in modes {
            for (lambda, g) in m {
                // ∂√λ/∂v = ∂λ/∂v / (2√λ).
                let d = 0.5 / (lambda.sqrt() * self.scale);
                let mut row: Vec<f64> = g.iter().map(|v| -v * d).collect();
                row.push(1.0);
                jacobian.push(row);
            }
        }
        jacobian.extend(static_rows);
        let mut objective = vec![0.0; n + 1];
        objective[n] = -1.0;
        Ok(Gradients {
            objective,
            jacobian,
        })
    }

    /// The Hessian of the frequency rows −√λ_k(c)/s (or −√λ_k(c)/ω_min with a floor)
    /// weighted by their multipliers, from the models' eigenvalue Hessians (see
    /// [`super::hessian`]); the mass row, β and the objective are linear. `None` with static
    /// limits (their responses have no Hessian here) or where the model has none.
    fn lagrangian_hessian(
        &mut self,
        x: &[f64],
        _objective_weight: f64,
        multipliers: &[f64],
    ) -> Result<Option<nalgebra::DMatrix<f64>>> {
        if self.max_deflection_m.is_some()
            || self.stress_limit.is_some()
            || !self.reference.has_eigen_hessians()
        {
            return Ok(None);
        }
        let n = self.n_design();
        let first_row = usize::from(self.frequency_floor.is_none());
        let divisor = self.frequency_floor.unwrap_or(self.scale);
        // Per case, the modes whose rows carry a multiplier (none: nothing to compute).
        let counts: Vec<usize> = (0..self.cases().len())
            .map(|c| {
                (0..2)
                    .filter(|k| multipliers[first_row + 2 * c + k] != 0.0)
                    .map(|k| k + 1)
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        // The modes of the analysis at x (the SQP asked for the gradients there first).
        self.analyse(&x[..n])?;
        let arm = self.arm_at(&x[..n])?;
        let analysis = self.analysed.as_ref().expect("analysed");
        let reference = &self.reference;
        let cases = self.cases();
        let hessians: Vec<Option<Vec<nalgebra::DMatrix<f64>>>> = (0..cases.len())
            .into_par_iter()
            .map(|c| {
                let modes: Vec<(f64, &[f64])> = (0..counts[c])
                    .map(|k| (analysis.modes[c][k].0, analysis.shapes[c][k].as_slice()))
                    .collect();
                if modes.is_empty() {
                    return Ok(Some(Vec::new()));
                }
                let (angles, payload) = &cases[c];
                arm.with_payload(*payload)
                    .eigen_hessians(reference, angles, &modes)
            })
            .collect::<Result<_>>()?;
        let mut total = nalgebra::DMatrix::<f64>::zeros(self.dimension(), self.dimension());
        for (c, hessians) in hessians.into_iter().enumerate() {
            let Some(hessians) = hessians else {
                return Ok(None);
            };
            for (k, h) in hessians.iter().enumerate() {
                let w = multipliers[first_row + 2 * c + k];
                if w == 0.0 {
                    continue;
                }
                let (lambda, g) = &analysis.modes[c][k];
                let root = super::hessian::square_root_hessian(*lambda, g, h);
                let mut block = total.view_mut((0, 0), (n, n));
                block -= root * (w / divisor);
            }
        }
        Ok(Some(total))
    }
}

/// ds_e/dv_e = s_ref,e over a spatial arm's elements: section scales s against their
/// ratios v to `reference`.
fn scale_chain(reference: &SpatialArm) -> Vec<f64> {
    reference
        .flexible_links()
        .flat_map(|l| l.scales.iter().copied())
        .collect()
}

/// ∂/∂v_e = ∂/∂x_e · dx_e/dv_e.
fn chain(g: &[f64], dx_dv: &[f64]) -> Vec<f64> {
    g.iter().zip(dx_dv).map(|(a, b)| a * b).collect()
}

impl Arm {
    /// dx_e/dv_e = A_ref,e / (dA/dx)(x_e) over the flexible links' elements: design values
    /// x against area ratios v to `reference`.
    fn dx_dv(&self, reference: &Arm) -> Vec<f64> {
        let mut dx_dv = Vec::new();
        for (link, base) in self.flexible_links().zip(reference.flexible_links()) {
            for e in 0..link.n_elements() {
                dx_dv.push(
                    base.element_properties(e).section.area_m2
                        / link.element_properties(e).section.d_area,
                );
            }
        }
        dx_dv
    }
}

/// Every mode's eigenvalue with its gradient over the ratios: `gradient(λ, φ)` over the
/// design values, times their derivatives over the ratios `chain`.
fn chained(
    modes: &super::ArmModes,
    chain: &[f64],
    gradient: impl Fn(f64, &[f64]) -> Vec<f64>,
) -> Vec<(f64, Vec<f64>)> {
    modes
        .eigenvalues
        .iter()
        .zip(&modes.shapes)
        .map(|(&lambda, phi)| {
            let g = gradient(lambda, phi);
            (lambda, g.iter().zip(chain).map(|(a, b)| a * b).collect())
        })
        .collect()
}

impl DesignableArm for Arm {
    const FILE_SECTION: &'static str = "arm";

    fn has_eigen_hessians(&self) -> bool {
        true
    }

    /// Over the ratios v, x_e(v) inverting v = A(x)/A_ref: ∂²λ/∂v_i∂v_j = x′_i x′_j
    /// ∂²λ/∂x_i∂x_j + δ_ij x″_i ∂λ/∂x_i with x″ = −x′³ A″(x)/A_ref (A″ by a central
    /// difference of the analytic A′).
    fn eigen_hessians(
        &self,
        reference: &Arm,
        angles_rad: &[f64],
        modes: &[(f64, &[f64])],
    ) -> Result<Option<Vec<nalgebra::DMatrix<f64>>>> {
        let dx_dv = self.dx_dv(reference);
        let mut d2x_dv2 = Vec::with_capacity(dx_dv.len());
        for (link, base) in self.flexible_links().zip(reference.flexible_links()) {
            for e in 0..link.n_elements() {
                let (x, section) = (link.design[e], link.section_of(e));
                let step = 1e-4 * x;
                let d2a = (section.properties(x + step).d_area
                    - section.properties(x - step).d_area)
                    / (2.0 * step);
                let xp = dx_dv[d2x_dv2.len()];
                d2x_dv2.push(-xp * xp * xp * d2a / base.element_properties(e).section.area_m2);
            }
        }
        let system = self.assemble(angles_rad)?;
        let modes: Vec<(f64, &[f64], Vec<f64>)> = modes
            .iter()
            .map(|&(lambda, phi)| (lambda, phi, system.eigenvalue_gradient(self, lambda, phi)))
            .collect();
        let n = dx_dv.len();
        let hessians = system.eigenvalue_hessians(self, &modes)?;
        Ok(Some(
            hessians
                .iter()
                .zip(&modes)
                .map(|(h, (_, _, g))| {
                    let mut hv =
                        nalgebra::DMatrix::from_fn(n, n, |i, j| dx_dv[i] * h[(i, j)] * dx_dv[j]);
                    for i in 0..n {
                        hv[(i, i)] += g[i] * d2x_dv2[i];
                    }
                    hv
                })
                .collect(),
        ))
    }

    /// Area ratios; a size bound r on the design value x bounds v at A(r x)/A(x).
    fn design_layout(&self, lower_ratio: f64, upper_ratio: f64) -> Result<DesignLayout> {
        self.validate()?;
        let mut layout = DesignLayout {
            mass_per_ratio: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
        };
        for link in self.flexible_links() {
            for e in 0..link.n_elements() {
                let p = link.element_properties(e);
                let area = p.section.area_m2;
                layout
                    .mass_per_ratio
                    .push(p.density_kg_m3 * p.length_m * area);
                let x = link.design[e];
                let section = link.section_of(e);
                layout
                    .lower
                    .push(section.properties(lower_ratio * x).area_m2 / area);
                layout
                    .upper
                    .push(section.properties(upper_ratio * x).area_m2 / area);
            }
        }
        Ok(layout)
    }

    fn at_ratios(&self, v: &[f64]) -> Result<Arm> {
        let mut arm = self.clone();
        let mut k = 0;
        for link in arm.links.iter_mut().filter(|l| !l.is_rigid()) {
            let n = link.n_elements();
            let mut design = Vec::with_capacity(n);
            for e in 0..n {
                let r = v[k + e];
                if !(r.is_finite() && r > 0.0) {
                    return Err(Error::invalid(
                        "design",
                        format!("area ratio {r} is not positive"),
                    ));
                }
                let area = link.element_properties(e).section.area_m2;
                design.push(link.section_of(e).design_for_area(r * area)?);
            }
            *link = link.with_design(design)?;
            k += n;
        }
        Ok(arm)
    }

    fn payload(&self) -> Payload {
        self.payload
    }

    fn mass_kg(&self) -> f64 {
        self.flexible_links().map(Link::mass_kg).sum()
    }

    fn with_payload(&self, payload: Payload) -> Self {
        Arm {
            payload,
            ..self.clone()
        }
    }

    /// ∂/∂v_e = ∂/∂x_e · A_ref,e / (dA/dx)(x_e).
    fn case_responses(
        &self,
        reference: &Arm,
        angles_rad: &[f64],
        count: usize,
        statics: Option<&StaticRequest>,
    ) -> Result<CaseResponses> {
        let dx_dv = self.dx_dv(reference);
        let system = self.assemble(angles_rad)?;
        let (eigenpairs, shapes) = if count == 0 {
            (Vec::new(), Vec::new())
        } else {
            let modes = system.lowest_modes(count)?;
            let pairs = chained(&modes, &dx_dv, |l, phi| {
                system.eigenvalue_gradient(self, l, phi)
            });
            (pairs, modes.shapes)
        };
        let Some(request) = statics else {
            return Ok(CaseResponses {
                eigenpairs,
                shapes,
                ..CaseResponses::default()
            });
        };
        let load = &request.load;
        let r = system.tip_deflection(load)?;
        let deflection = request.deflection.then(|| {
            let g = system.deflection_gradient(self, load, &r);
            (r.deflection_m, chain(&g, &dx_dv))
        });
        let stress = match request.stress {
            Some(agg) => Some(CaseStress::over_ratios(
                system.stress(self, load, &r, agg.ks_parameter, agg.reference_pa, true)?,
                &dx_dv,
            )),
            None => None,
        };
        Ok(CaseResponses {
            eigenpairs,
            shapes,
            deflection,
            stress,
        })
    }
}

impl DesignableArm for SpatialArm {
    const FILE_SECTION: &'static str = "spatial_arm";

    /// Not with a rigid link (its nodes are held by the chain, not by the nodal K).
    fn has_eigen_hessians(&self) -> bool {
        !self.links.iter().any(SpatialLink::is_rigid)
    }

    /// ∂²/∂v_i∂v_j = s_ref,i s_ref,j ∂²/∂s_i∂s_j (the scales are linear in the ratios).
    fn eigen_hessians(
        &self,
        reference: &SpatialArm,
        angles_rad: &[f64],
        modes: &[(f64, &[f64])],
    ) -> Result<Option<Vec<nalgebra::DMatrix<f64>>>> {
        let ds_dv = scale_chain(reference);
        let system = self.assemble(angles_rad)?;
        let modes: Vec<(f64, &[f64], Vec<f64>)> = modes
            .iter()
            .map(|&(lambda, phi)| (lambda, phi, system.eigenvalue_gradient(self, lambda, phi)))
            .collect();
        let n = ds_dv.len();
        Ok(system.eigenvalue_hessians(self, &modes)?.map(|hessians| {
            hessians
                .iter()
                .map(|h| nalgebra::DMatrix::from_fn(n, n, |i, j| ds_dv[i] * h[(i, j)] * ds_dv[j]))
                .collect()
        }))
    }

    /// Section scales: the linear size goes as √s, so a size bound r bounds v at r².
    fn design_layout(&self, lower_ratio: f64, upper_ratio: f64) -> Result<DesignLayout> {
        self.validate()?;
        let mut layout = DesignLayout {
            mass_per_ratio: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
        };
        for link in self.flexible_links() {
            for s in &link.scales {
                layout
                    .mass_per_ratio
                    .push(link.element_mass_per_scale() * s);
                layout.lower.push(lower_ratio * lower_ratio);
                layout.upper.push(upper_ratio * upper_ratio);
            }
        }
        Ok(layout)
    }

    fn at_ratios(&self, v: &[f64]) -> Result<SpatialArm> {
        let mut arm = self.clone();
        let mut k = 0;
        for link in arm.links.iter_mut().filter(|l| !l.is_rigid()) {
            for s in link.scales.iter_mut() {
                let r = v[k];
                if !(r.is_finite() && r > 0.0) {
                    return Err(Error::invalid(
                        "design",
                        format!("section scale ratio {r} is not positive"),
                    ));
                }
                *s *= r;
                k += 1;
            }
        }
        Ok(arm)
    }

    fn payload(&self) -> Payload {
        self.payload
    }

    fn mass_kg(&self) -> f64 {
        self.flexible_links().map(SpatialLink::mass_kg).sum()
    }

    fn with_payload(&self, payload: Payload) -> Self {
        SpatialArm {
            payload,
            ..self.clone()
        }
    }

    /// ∂/∂v_e = ∂/∂s_e · s_ref,e.
    fn case_responses(
        &self,
        reference: &SpatialArm,
        angles_rad: &[f64],
        count: usize,
        statics: Option<&StaticRequest>,
    ) -> Result<CaseResponses> {
        let ds_dv = scale_chain(reference);
        let system = self.assemble(angles_rad)?;
        let (eigenpairs, shapes) = if count == 0 {
            (Vec::new(), Vec::new())
        } else {
            let modes = system.lowest_modes(count)?;
            let pairs = chained(&modes, &ds_dv, |l, phi| {
                system.eigenvalue_gradient(self, l, phi)
            });
            (pairs, modes.shapes)
        };
        let Some(request) = statics else {
            return Ok(CaseResponses {
                eigenpairs,
                shapes,
                ..CaseResponses::default()
            });
        };
        let load = &request.load;
        let r = system.tip_deflection(load)?;
        let deflection = request.deflection.then(|| {
            let g = system.deflection_gradient(self, load, &r);
            (r.deflection_m, chain(&g, &ds_dv))
        });
        let stress = match request.stress {
            Some(agg) => Some(CaseStress::over_ratios(
                system.stress(self, load, &r, agg.ks_parameter, agg.reference_pa, true)?,
                &ds_dv,
            )),
            None => None,
        };
        Ok(CaseResponses {
            eigenpairs,
            shapes,
            deflection,
            stress,
        })
    }
}

impl ArmSystem {
    /// ∂λ/∂x_e over every element of the arm (design values x), for an M-normalised
    /// mode `phi` of eigenvalue `lambda`.
    pub fn eigenvalue_gradient(&self, arm: &Arm, lambda: f64, phi: &[f64]) -> Vec<f64> {
        self.design_forms(arm, |k, dk, dm| {
            let u = self.maps[k].gather(phi);
            (u.transpose() * dk * u)[(0, 0)] - lambda * (u.transpose() * dm * u)[(0, 0)]
        })
    }
}
