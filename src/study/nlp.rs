//! A [`Formulation`] as a nonlinear program.
//!
//! # Variables
//! The area ratios v_e = A_e / A_ref,e of the elements (A_ref the reference link's areas),
//! not the diameters: the link mass Σ ρ h_e A_ref,e v_e is then *linear*, so every QP step
//! keeps a mass equality exactly, and all variables are of unit size. Diameters follow from
//! v through [`Section::design_for_area`]; gradients by the chain rule
//! ∂/∂v_e = (A_ref,e / (dA/dx)_e) ∂/∂x_e. Auxiliary variables of the bound form follow.
//!
//! # Objective
//! Values are scaled to O(1): by the uniform link's value of the same case where the
//! objective is relative, else by one common reference value (the uniform link's value
//! on the first case; for a bandwidth f_{k+1} − f_k, its f_k), so that a worst case over
//! cases compares the values themselves.
//! * direct: minimise ±Σ w_j r_j/s_j (one case, or a weighted sum);
//! * max-min: maximise β subject to β ≤ r_j/s_j for every case j; a frequency f_k also
//!   gets β ≤ f_{k+1}/s_j, so that the objective stays smooth where f_k and f_{k+1} meet;
//! * min-max: minimise t subject to t ≥ r_j/s_j;
//! * a maximised bandwidth f_{k+1} − f_k: per case β_j ≤ f_{k+1}/s, f_{k+2}/s and
//!   γ_j ≥ f_k/s, f_{k−1}/s; maximise β − γ for one case, else t ≤ β_j − γ_j.
//!
//! # Constraints
//! The mass budget (m − α M)/M (= 0 or ≤ 0) first, then every constraint row r/b − 1 ≤ 0
//! (at most), 1 − r/b ≤ 0 (at least) or r/b − 1 = 0, then the rows of the bound form.

use super::cases::{CaseAnalysis, Needs};
use super::formulation::{Formulation, MassRule, OverCases, Relation, Sense};
use super::response::{Configuration, Response};
use crate::analysis::modal::mac;
use crate::analysis::ModalSettings;
use crate::error::{Error, Result};
use crate::fem::Section;
use crate::optim::{ConstraintKind, Gradients, NlpProblem, Values};
use nalgebra::DMatrix;

/// One row of the bound form: aux variable `aux` against `response` on `case`, scaled by
/// `scale`. `upper`: aux ≤ r/s (a maximised quantity's floor); else aux ≥ r/s.
#[derive(Clone, Debug)]
struct BoundRow {
    aux: usize,
    response: Response,
    case: usize,
    scale: f64,
    upper: bool,
}

/// A constraint row.
#[derive(Clone, Debug)]
struct ConstraintRow {
    response: Response,
    case: usize,
    relation: Relation,
    /// The bound in the response's unit.
    bound: f64,
}

/// How the objective is written.
#[derive(Clone, Debug)]
enum Layout {
    /// ±Σ w_j r_j/s_j, no auxiliary variables.
    Direct {
        sign: f64,
        terms: Vec<(usize, f64, f64)>,
    },
    /// Minimise Σ c_a · aux_a over the auxiliary variables, with the rows of the bound
    /// form (and, for several bandwidth cases, rows t − (β_j − γ_j) ≤ 0).
    Bound {
        n_aux: usize,
        cost: Vec<f64>,
        rows: Vec<BoundRow>,
        /// (t, β_j, γ_j) of a worst-case bandwidth.
        differences: Vec<(usize, usize, usize)>,
    },
}

/// A second size per element: x = (v, w) with v_e = A_e/A_ref,e (the mass stays linear)
/// and w_e = s_e/s_ref,e, the second size over its reference. For a rectangle s = b (the
/// width) and the height is h = v h_ref / w; for a tube s = τ = t/D (the wall-thickness
/// ratio), A = πD²τ(1 − τ), and the outer diameter is D = √(v A_ref / (πτ(1 − τ))).
#[derive(Clone, Debug)]
struct WidthSpace {
    kind: super::formulation::SecondSize,
    reference_second: Vec<f64>,
    reference_depths: Vec<f64>,
    reference_area: Vec<f64>,
    depth_lower_m: Vec<f64>,
    depth_upper_m: Vec<f64>,
    design: super::formulation::WidthDesign,
}

/// One section row over (v_e, w_e), ≤ 0: `a·v + b·w + c·w²`: the depth bounds and the
/// height-to-width limits of a rectangle,
/// (h_lo/h_ref) w − v ≤ 0, v − (h_hi/h_ref) w ≤ 0, v − r_max (b_ref/h_ref) w² ≤ 0 and
/// r_min (b_ref/h_ref) w² − v ≤ 0; the diameter bounds of a tube,
/// (πD_lo²/A_ref)(τ − τ²) − v ≤ 0 and v − (πD_hi²/A_ref)(τ − τ²) ≤ 0 with τ = τ_ref w.
#[derive(Clone, Copy, Debug)]
struct SectionRow {
    element: usize,
    v: f64,
    w: f64,
    w2: f64,
}

impl WidthSpace {
    fn is_tube(&self) -> bool {
        self.kind == super::formulation::SecondSize::WallRatio
    }

    /// The depth (height or outer diameter) of element e at (v, w).
    fn depth(&self, e: usize, v: f64, w: f64) -> f64 {
        if self.is_tube() {
            let tau = w * self.reference_second[e];
            (v * self.reference_area[e] / (std::f64::consts::PI * tau * (1.0 - tau))).sqrt()
        } else {
            v * self.reference_depths[e] / w
        }
    }

    /// ∂depth/∂v at fixed w: h/v for a rectangle, D/(2v) for a tube.
    fn d_depth_dv(&self, v: f64, depth: f64) -> f64 {
        if self.is_tube() {
            0.5 * depth / v
        } else {
            depth / v
        }
    }

    /// ∂/∂w of a response with gradients `g_depth`, `g_second` in the depth and the
    /// second size: s_ref (∂/∂s + ∂depth/∂s|_v ∂/∂depth).
    fn second_gradient(&self, e: usize, w: f64, depth: f64, g_depth: f64, g_second: f64) -> f64 {
        let s_ref = self.reference_second[e];
        let d_depth = if self.is_tube() {
            let tau = w * s_ref;
            -depth * (1.0 - 2.0 * tau) / (2.0 * tau * (1.0 - tau))
        } else {
            -depth / (w * s_ref)
        };
        s_ref * (g_second + d_depth * g_depth)
    }

    /// The section rows, per element.
    fn rows(&self) -> Vec<SectionRow> {
        let d = &self.design;
        let mut out = Vec::new();
        for e in 0..self.reference_second.len() {
            if self.is_tube() {
                let t = self.reference_second[e];
                let unit = std::f64::consts::PI / self.reference_area[e];
                let (lo, hi) = (
                    unit * self.depth_lower_m[e].powi(2),
                    unit * self.depth_upper_m[e].powi(2),
                );
                out.push(SectionRow {
                    element: e,
                    v: -1.0,
                    w: lo * t,
                    w2: -lo * t * t,
                });
                out.push(SectionRow {
                    element: e,
                    v: 1.0,
                    w: -hi * t,
                    w2: hi * t * t,
                });
                continue;
            }
            let (b, h) = (self.reference_second[e], self.reference_depths[e]);
            out.push(SectionRow {
                element: e,
                v: -1.0,
                w: self.depth_lower_m[e] / h,
                w2: 0.0,
            });
            out.push(SectionRow {
                element: e,
                v: 1.0,
                w: -self.depth_upper_m[e] / h,
                w2: 0.0,
            });
            if let Some(r) = d.max_height_to_width {
                out.push(SectionRow {
                    element: e,
                    v: 1.0,
                    w: 0.0,
                    w2: -r * b / h,
                });
            }
            if let Some(r) = d.min_height_to_width {
                out.push(SectionRow {
                    element: e,
                    v: -1.0,
                    w: 0.0,
                    w2: r * b / h,
                });
            }
        }
        out
    }
}

/// A [`Formulation`] as an [`NlpProblem`] in the area ratios v (plus the auxiliary
/// variables of the bound form).
pub struct StudyProblem {
    pub formulation: Formulation,
    section: Section,
    reference_area: Vec<f64>,
    element_mass_per_ratio: Vec<f64>,
    reference_mass: f64,
    analyses: Vec<CaseAnalysis>,
    needs: Vec<Needs>,
    modal: ModalSettings,
    analysed_at: Option<Vec<f64>>,
    layout: Layout,
    constraint_rows: Vec<ConstraintRow>,
    /// With element widths as variables: the reference widths and heights, and the
    /// section rows (height bounds and height-to-width limits) that follow the constraint
    /// rows.
    widths: Option<WidthSpace>,
    /// Shape (nodal coordinates) of the objective's mode on the first case at the last
    /// accepted design.
    goal_shape: Option<Vec<f64>>,
    /// Times the objective's mode changed identity between accepted designs (its previous
    /// shape matching another mode better, MAC < 0.8 with its own).
    pub mode_switches: usize,
}

impl StudyProblem {
    /// Validate the formulation, analyse the reference link on every case (scales and
    /// relative bounds) and lay out the program.
    pub fn new(formulation: Formulation) -> Result<Self> {
        formulation.validate()?;
        let link = &formulation.reference;
        let n = link.n_elements();
        let section = link.section;
        let reference_area: Vec<f64> = (0..n)
            .map(|e| link.element_properties(e).section.area_m2)
            .collect();
        let widths = formulation.widths.as_ref().map(|design| WidthSpace {
            kind: design.kind,
            reference_second: link
                .second_sizes
                .clone()
                .expect("validated: second-size variables come with element sizes"),
            reference_depths: link.design.clone(),
            reference_area: reference_area.clone(),
            depth_lower_m: formulation.lower_m.clone(),
            depth_upper_m: formulation.upper_m.clone(),
            design: design.clone(),
        });
        let n_vars = if widths.is_some() { 2 * n } else { n };
        let element_mass_per_ratio: Vec<f64> = (0..n)
            .map(|e| link.material.density_kg_m3 * link.element_lengths_m[e] * reference_area[e])
            .collect();
        let reference_mass = link.mass_kg();
        let needs: Vec<Needs> = (0..formulation.cases.len())
            .map(|j| formulation.needs(j))
            .collect();
        let analyses = formulation
            .cases
            .iter()
            .enumerate()
            .map(|(k, &case)| {
                let analysis = CaseAnalysis::new(
                    link,
                    formulation.supports,
                    formulation.hub,
                    formulation.joint,
                    case,
                    formulation.tip_force_n,
                )?
                .with_stress_parameters(
                    formulation.stress_ks_parameter,
                    crate::analysis::stress::stress_scale(
                        &formulation.reference,
                        formulation.tip_force_n,
                        formulation.static_gravity_m_s2,
                    ),
                );
                let analysis = analysis.with_static_gravity(formulation.static_gravity_m_s2);
                let analysis = match formulation.buckling_loads {
                    Some((tip, g)) => analysis.with_buckling_loads(tip, g),
                    None => analysis,
                };
                Ok(match &formulation.dynamics {
                    Some((sims, exponent)) => analysis.with_simulation(sims[k].clone(), *exponent),
                    None => analysis,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut problem = StudyProblem {
            formulation,
            section,
            reference_area,
            element_mass_per_ratio,
            reference_mass,
            analyses,
            needs,
            modal: ModalSettings::default(),
            analysed_at: None,
            layout: Layout::Direct {
                sign: 1.0,
                terms: vec![],
            },
            constraint_rows: vec![],
            widths,
            goal_shape: None,
            mode_switches: 0,
        };
        problem.analyse(&vec![1.0; n_vars])?;
        problem.lay_out()?;
        if let Some((c, j)) = problem.objective_mode() {
            let (_, modes) = problem.analyses[0].modal(c);
            problem.goal_shape = Some(modes.elastic_shapes()[j].clone());
        }
        Ok(problem)
    }

    pub fn n_elements(&self) -> usize {
        self.formulation.n_elements()
    }

    /// Design variables: one per element, two with widths (v then w).
    pub fn n_vars(&self) -> usize {
        if self.widths.is_some() {
            2 * self.n_elements()
        } else {
            self.n_elements()
        }
    }

    /// The value of `response` on `case` at the last analysed design.
    fn value(&self, response: &Response, case: usize) -> f64 {
        match response {
            Response::Mass => self.mass_of_ratios(self.analysed_at.as_deref().expect("analysed")),
            r => r.value(&self.analyses[case]),
        }
    }

    /// ∂(value)/∂(v, w) over the design variables, padded with zeros to the program's
    /// dimension. `dx_dv`: ∂h_e/∂v_e. With widths, h = v h_ref / w and b = w b_ref give
    /// ∂/∂v = (h/v) ∂/∂h and ∂/∂w = b_ref ∂/∂b − (h/w) ∂/∂h.
    fn ratio_gradient(
        &mut self,
        response: &Response,
        case: usize,
        dx_dv: &[f64],
    ) -> Result<Vec<f64>> {
        let n = self.n_elements();
        let mut g = match response {
            Response::Mass => self.element_mass_per_ratio.clone(),
            r => {
                let gh = r.gradient(&self.analyses[case])?;
                let mut g: Vec<f64> = gh.iter().zip(dx_dv).map(|(a, b)| a * b).collect();
                if let Some(space) = &self.widths {
                    let x = self.analysed_at.clone().expect("analysed");
                    let depths = self.analyses[case].clamped.link().design.clone();
                    let analysis = &mut self.analyses[case];
                    analysis.set_derivative_variable(crate::fem::DesignVariable::Second);
                    let gs = r.gradient(analysis);
                    analysis.set_derivative_variable(crate::fem::DesignVariable::Primary);
                    let gs = gs?;
                    g.extend(
                        (0..n).map(|e| space.second_gradient(e, x[n + e], depths[e], gh[e], gs[e])),
                    );
                }
                g
            }
        };
        g.resize(self.dimension(), 0.0);
        Ok(g)
    }

    /// ∂x_e/∂v_e of every element at `design` without width variables: v = A(x)/A_ref, so
    /// x′ = A_ref/A′(x).
    fn design_per_ratio(&self, design: &[f64]) -> Vec<f64> {
        design
            .iter()
            .zip(&self.reference_area)
            .map(|(&d, &a)| a / self.section.properties(d).d_area)
            .collect()
    }

    /// total += `weight` ∂²(value)/∂v∂v over the area ratios, for a response that
    /// [`Response::has_hessian`] (the caller asks). With x_e(v_e) the element's design
    /// variable, ∂²r/∂v∂v = D (∂²r/∂x∂x) D + diag(∂r/∂x_e · x_e″), D = diag(x_e′). Mass is
    /// linear.
    fn add_ratio_hessian(
        &self,
        total: &mut DMatrix<f64>,
        (response, case, weight): (&Response, usize, f64),
        dx_dv: &[f64],
        d2x_dv2: &[f64],
    ) -> Result<()> {
        if *response == Response::Mass || weight == 0.0 {
            return Ok(());
        }
        let analysis = &self.analyses[case];
        let hx = response
            .hessian(analysis)?
            .expect("the caller asked has_hessian");
        let gx = response.gradient(analysis)?;
        let n = self.n_elements();
        for i in 0..n {
            for j in 0..n {
                total[(i, j)] += weight * dx_dv[i] * hx[(i, j)] * dx_dv[j];
            }
            total[(i, i)] += weight * gx[i] * d2x_dv2[i];
        }
        Ok(())
    }

    /// The objective's and constraints' rows, from the analyses of the reference link.
    fn lay_out(&mut self) -> Result<()> {
        let f = self.formulation.clone();
        let o = &f.objective;
        let terms = f.cases_of(&o.response, &[]);
        // Scales: the uniform value per case (relative), else one common reference.
        let common = match o.response {
            Response::Bandwidth {
                configuration,
                lower_mode,
            } => self.value(
                &Response::Frequency {
                    configuration,
                    mode: lower_mode,
                },
                0,
            ),
            Response::FrequencyRatio { .. } => 1.0,
            r => self.value(&r, 0),
        };
        let scale = |p: &Self, case: usize| -> f64 {
            if o.relative {
                p.value(&o.response, case)
            } else {
                common
            }
        };
        for &j in &terms {
            let v = scale(self, j);
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(
                    "optimise.objective",
                    format!(
                        "the uniform link's {} is {v} on case {}: it cannot scale the objective",
                        o.response.name(),
                        j + 1
                    ),
                ));
            }
        }
        self.layout = if !o.bound_form(terms.len()) {
            let sign = if o.sense == Sense::Maximise {
                -1.0
            } else {
                1.0
            };
            let weights = match &o.over {
                OverCases::WeightedSum(w) => w.clone(),
                OverCases::WorstCase => vec![1.0; terms.len()],
            };
            Layout::Direct {
                sign,
                terms: terms
                    .iter()
                    .zip(&weights)
                    .map(|(&j, &w)| (j, scale(self, j), w))
                    .collect(),
            }
        } else {
            self.bound_layout(&f, &terms, &scale)
        };
        self.constraint_rows = self.constraint_rows_of(&f)?;
        Ok(())
    }

    /// The bound form of the objective: auxiliary variables bounding the response in every
    /// case, each term of the case scaled by `scale`.
    fn bound_layout(
        &self,
        f: &Formulation,
        terms: &[usize],
        scale: &dyn Fn(&Self, usize) -> f64,
    ) -> Layout {
        let o = &f.objective;
        // Auxiliary variables follow the design variables.
        let n = self.n_vars();
        let mut rows = Vec::new();
        let mut differences = Vec::new();
        let (n_aux, cost) = match (o.response, o.sense) {
            (
                Response::Bandwidth {
                    configuration,
                    lower_mode,
                },
                Sense::Maximise,
            ) => {
                let single = terms.len() == 1;
                let first = if single { 0 } else { 1 };
                let freq = |mode: usize| Response::Frequency {
                    configuration,
                    mode,
                };
                for (i, &j) in terms.iter().enumerate() {
                    let (b, g) = (n + first + 2 * i, n + first + 2 * i + 1);
                    let s = scale(self, j);
                    for mode in [lower_mode + 1, lower_mode + 2] {
                        rows.push(BoundRow {
                            aux: b,
                            response: freq(mode),
                            case: j,
                            scale: s,
                            upper: true,
                        });
                    }
                    for mode in (lower_mode.saturating_sub(1).max(1))..=lower_mode {
                        rows.push(BoundRow {
                            aux: g,
                            response: freq(mode),
                            case: j,
                            scale: s,
                            upper: false,
                        });
                    }
                    if !single {
                        differences.push((n, b, g));
                    }
                }
                if single {
                    (2, vec![-1.0, 1.0])
                } else {
                    let mut c = vec![0.0; 1 + 2 * terms.len()];
                    c[0] = -1.0;
                    (c.len(), c)
                }
            }
            (r, sense) => {
                let upper = sense == Sense::Maximise;
                for &j in terms {
                    let s = scale(self, j);
                    let modes: Vec<Response> = match r {
                        Response::Frequency {
                            configuration,
                            mode,
                        } if upper && !f.track_mode => vec![
                            r,
                            Response::Frequency {
                                configuration,
                                mode: mode + 1,
                            },
                        ],
                        _ => vec![r],
                    };
                    for m in modes {
                        rows.push(BoundRow {
                            aux: n,
                            response: m,
                            case: j,
                            scale: s,
                            upper,
                        });
                    }
                }
                (1, vec![if upper { -1.0 } else { 1.0 }])
            }
        };
        Layout::Bound {
            n_aux,
            cost,
            rows,
            differences,
        }
    }

    /// The constraint rows of every case, with relative bounds resolved on the uniform
    /// link.
    fn constraint_rows_of(&self, f: &Formulation) -> Result<Vec<ConstraintRow>> {
        let mut rows = Vec::new();
        for c in &f.constraints {
            for j in f.cases_of(&c.response, &c.cases) {
                let uniform = self.value(&c.response, j);
                let bound = if c.relative {
                    c.bound * uniform
                } else {
                    c.bound
                };
                if !(bound.is_finite() && bound > 0.0) {
                    return Err(Error::invalid(
                        &c.field,
                        format!("gives a bound of {bound} for case {}", j + 1),
                    ));
                }
                rows.push(ConstraintRow {
                    response: c.response,
                    case: j,
                    relation: c.relation,
                    bound,
                });
            }
        }
        Ok(rows)
    }

    /// Diameters (design values) of area ratios v (with widths, x = (v, w): the heights).
    pub fn design_of(&self, x: &[f64]) -> Result<Vec<f64>> {
        if let Some(space) = &self.widths {
            let n = self.n_elements();
            return (0..n)
                .map(|e| {
                    let (v, w) = (x[e], x[n + e]);
                    if !(v.is_finite() && v > 0.0 && w.is_finite() && w > 0.0) {
                        return Err(Error::invalid(
                            "design",
                            format!(
                                "element {e}: area ratio {v} or width ratio {w} is not positive"
                            ),
                        ));
                    }
                    Ok(space.depth(e, v, w))
                })
                .collect();
        }
        let v = x;
        v.iter()
            .zip(&self.reference_area)
            .map(|(&r, &a)| {
                if !(r.is_finite() && r > 0.0) {
                    return Err(Error::invalid(
                        "design",
                        format!("area ratio {r} is not positive"),
                    ));
                }
                self.section.design_for_area(r * a)
            })
            .collect()
    }

    /// The element widths of design variables x = (v, w), if widths are variables.
    pub fn widths_of(&self, x: &[f64]) -> Option<Vec<f64>> {
        let n = self.n_elements();
        self.widths.as_ref().map(|space| {
            (0..n)
                .map(|e| x[n + e] * space.reference_second[e])
                .collect()
        })
    }

    /// The program of `formulation` and its start point from the design `start_m` (m per
    /// element): [`StudyProblem::new`], then [`StudyProblem::start_point`] of its ratios.
    pub fn starting_at(formulation: Formulation, start_m: &[f64]) -> Result<(Self, Vec<f64>)> {
        let mut nlp = Self::new(formulation)?;
        let ratios = nlp.ratios_of(start_m);
        let x0 = nlp.start_point(&ratios)?;
        Ok((nlp, x0))
    }

    /// Design variables of design values x (with widths: at the reference widths).
    pub fn ratios_of(&self, x: &[f64]) -> Vec<f64> {
        if let Some(space) = &self.widths {
            // At the reference second sizes A ∝ h (rectangle) or D² (tube).
            let power = if space.is_tube() { 2 } else { 1 };
            let mut out: Vec<f64> = x
                .iter()
                .zip(&space.reference_depths)
                .map(|(h, r)| (h / r).powi(power))
                .collect();
            out.resize(2 * x.len(), 1.0);
            return out;
        }
        x.iter()
            .zip(&self.reference_area)
            .map(|(&d, &a)| self.section.properties(d).area_m2 / a)
            .collect()
    }

    pub fn mass_of_ratios(&self, v: &[f64]) -> f64 {
        v.iter()
            .zip(&self.element_mass_per_ratio)
            .map(|(a, b)| a * b)
            .sum()
    }

    /// Run every case's analyses at ratios v (cached). Sequentially: measured on the
    /// five-case payload-range problem, analysing the cases in parallel (rayon) made the
    /// run 28 % slower at n = 20 (one analysis takes about 40 µs, less than the threads
    /// cost), 20 % faster at n = 200 and 23 % slower at n = 1000, where the QP dominates.
    fn analyse(&mut self, v: &[f64]) -> Result<()> {
        if self.analysed_at.as_deref() == Some(v) {
            return Ok(());
        }
        let design = self.design_of(v)?;
        let widths = self.widths_of(v);
        for (a, needs) in self.analyses.iter_mut().zip(&self.needs) {
            if let Some(w) = &widths {
                a.set_widths(w);
            }
            a.analyse(&design, *needs, &self.modal)?;
        }
        self.analysed_at = Some(v.to_vec());
        Ok(())
    }

    /// The configuration and elastic mode (0-based) the objective follows on the first
    /// case, for frequency and bandwidth objectives.
    fn objective_mode(&self) -> Option<(Configuration, usize)> {
        match self.formulation.objective.response {
            Response::Frequency {
                configuration,
                mode,
            } => Some((configuration, mode - 1)),
            Response::Bandwidth {
                configuration,
                lower_mode,
            } => Some((configuration, lower_mode - 1)),
            _ => None,
        }
    }

    /// The elastic mode (0-based) whose shape matches the objective's mode at the last
    /// accepted design best, by the modal assurance criterion.
    fn tracked_index(&self) -> Option<usize> {
        let (c, k) = self.objective_mode()?;
        let Some(reference) = self.goal_shape.as_ref() else {
            return Some(k);
        };
        let (system, modes) = self.analyses[0].modal(c);
        let shapes = modes.elastic_shapes();
        Some(
            (0..shapes.len())
                .map(|j| (j, mac(system, reference, &shapes[j])))
                .fold(
                    (k, -1.0),
                    |best, (j, m)| if m > best.1 { (j, m) } else { best },
                )
                .0,
        )
    }

    /// The bound rows at the current analyses: with mode tracking, the one row follows
    /// the tracked mode.
    fn current_rows(&self) -> Vec<BoundRow> {
        let Layout::Bound { rows, .. } = &self.layout else {
            return vec![];
        };
        if !self.formulation.track_mode {
            return rows.clone();
        }
        let j = self.tracked_index().expect("a frequency objective");
        rows.iter()
            .map(|r| match r.response {
                Response::Frequency { configuration, .. } => BoundRow {
                    response: Response::Frequency {
                        configuration,
                        mode: j + 1,
                    },
                    ..r.clone()
                },
                _ => r.clone(),
            })
            .collect()
    }

    /// The elastic mode (0-based) the objective follows at the last analysed design.
    pub fn goal_mode_index(&self) -> Option<usize> {
        if self.formulation.track_mode {
            return self.tracked_index();
        }
        self.objective_mode().map(|(_, k)| k)
    }

    /// A feasible start: the given ratios clipped to the bounds and scaled to the mass
    /// budget, followed by the auxiliary variables at their tightest values.
    pub fn start_point(&mut self, v: &[f64]) -> Result<Vec<f64>> {
        let (lo, hi) = self.bounds();
        let n = self.n_elements();
        let nv = self.n_vars();
        let mut v: Vec<f64> = (0..nv).map(|e| v[e].clamp(lo[e], hi[e])).collect();
        let budget = self.formulation.mass_factor * self.reference_mass;
        let must_scale = match self.formulation.mass_rule {
            MassRule::Equal => true,
            MassRule::AtMost => self.mass_of_ratios(&v[..n]) > budget,
            MassRule::Free => false,
        };
        if must_scale {
            // Scale towards the budget; repeat because clipping moves the mass.
            for _ in 0..60 {
                let m = self.mass_of_ratios(&v[..n]);
                if (m - budget).abs() <= 1e-14 * budget {
                    break;
                }
                let s = budget / m;
                for e in 0..n {
                    v[e] = (v[e] * s).clamp(lo[e], hi[e]);
                }
            }
        }
        self.analyse(&v)?;
        let mut x = v;
        if let Layout::Bound {
            n_aux, differences, ..
        } = &self.layout
        {
            let (n_aux, differences) = (*n_aux, differences.clone());
            let mut aux: Vec<Option<f64>> = vec![None; n_aux];
            for r in self.current_rows() {
                let value = self.value(&r.response, r.case) / r.scale;
                let slot = &mut aux[r.aux - nv];
                *slot = Some(match (*slot, r.upper) {
                    (None, _) => value,
                    (Some(a), true) => a.min(value),
                    (Some(a), false) => a.max(value),
                });
            }
            if let Some(&(t, _, _)) = differences.first() {
                let t_value = differences
                    .iter()
                    .map(|&(_, b, g)| aux[b - nv].unwrap_or(0.0) - aux[g - nv].unwrap_or(0.0))
                    .fold(f64::INFINITY, f64::min);
                aux[t - nv] = Some(t_value);
            }
            x.extend(aux.into_iter().map(|a| a.unwrap_or(0.0)));
        }
        Ok(x)
    }

    /// At an accepted design: compare the objective's mode shape with the previous one
    /// (a mode switch when MAC < 0.8) and make it the new reference for tracking.
    fn accept_goal_shape(&mut self) {
        let Some((c, k)) = self.objective_mode() else {
            return;
        };
        let j = if self.formulation.track_mode {
            self.tracked_index().unwrap_or(k)
        } else {
            k
        };
        let (system, modes) = self.analyses[0].modal(c);
        let shapes = modes.elastic_shapes();
        let shape = shapes[j].clone();
        if let Some(previous) = &self.goal_shape {
            // The mode changed identity when the previous goal shape now matches another
            // mode better than the goal's, and matches the goal's poorly (MAC < 0.8): a long
            // step may change the goal mode's shape without any crossing.
            let own = mac(system, previous, &shape);
            let other = (0..shapes.len())
                .filter(|&i| i != j)
                .map(|i| mac(system, previous, &shapes[i]))
                .fold(0.0, f64::max);
            if own < 0.8 && other > own {
                self.mode_switches += 1;
            }
        }
        self.goal_shape = Some(shape);
    }

    fn n_aux(&self) -> usize {
        match &self.layout {
            Layout::Direct { .. } => 0,
            Layout::Bound { n_aux, .. } => *n_aux,
        }
    }

    fn constraint_value(row: &ConstraintRow, r: f64) -> f64 {
        match row.relation {
            Relation::AtMost | Relation::Equal => r / row.bound - 1.0,
            Relation::AtLeast => 1.0 - r / row.bound,
        }
    }
}

impl NlpProblem for StudyProblem {
    fn dimension(&self) -> usize {
        self.n_vars() + self.n_aux()
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let (mut lo, mut hi) = match &self.widths {
            None => (
                self.ratios_of(&self.formulation.lower_m),
                self.ratios_of(&self.formulation.upper_m),
            ),
            Some(space) => {
                // v within the areas of the bounds' corners (A = h b, or πD²τ(1 − τ),
                // increasing in τ < ½; the depth bounds themselves are section rows);
                // w = s / s_ref.
                let n = self.n_elements();
                let d = &space.design;
                let area = |depth: f64, second: f64| {
                    if space.is_tube() {
                        std::f64::consts::PI * depth * depth * second * (1.0 - second)
                    } else {
                        depth * second
                    }
                };
                let mut lo = Vec::with_capacity(2 * n);
                let mut hi = Vec::with_capacity(2 * n);
                for e in 0..n {
                    let a = self.reference_area[e];
                    lo.push(area(self.formulation.lower_m[e], d.lower_m[e]) / a);
                    hi.push(area(self.formulation.upper_m[e], d.upper_m[e]) / a);
                }
                for e in 0..n {
                    lo.push(d.lower_m[e] / space.reference_second[e]);
                    hi.push(d.upper_m[e] / space.reference_second[e]);
                }
                (lo, hi)
            }
        };
        for _ in 0..self.n_aux() {
            lo.push(0.0);
            hi.push(1e3);
        }
        (lo, hi)
    }

    fn linear_variables(&self) -> Vec<bool> {
        let mut v = vec![false; self.n_vars()];
        v.resize(self.dimension(), true);
        v
    }

    /// The area ratios: frequencies and deflections are closer to quadratic in the
    /// diameter-like √v than in v (the width ratios are learnt as they are).
    fn sqrt_variables(&self) -> Vec<bool> {
        let mut v = vec![true; self.n_elements()];
        v.resize(self.dimension(), false);
        v
    }

    fn constraint_kinds(&self) -> Vec<ConstraintKind> {
        let mut k = Vec::new();
        match self.formulation.mass_rule {
            MassRule::Equal => k.push(ConstraintKind::Equality),
            MassRule::AtMost => k.push(ConstraintKind::Inequality),
            MassRule::Free => {}
        }
        for row in &self.constraint_rows {
            k.push(match row.relation {
                Relation::Equal => ConstraintKind::Equality,
                _ => ConstraintKind::Inequality,
            });
        }
        if let Some(space) = &self.widths {
            k.extend(std::iter::repeat_n(
                ConstraintKind::Inequality,
                space.rows().len(),
            ));
        }
        if let Layout::Bound {
            rows, differences, ..
        } = &self.layout
        {
            k.extend(std::iter::repeat_n(
                ConstraintKind::Inequality,
                rows.len() + differences.len(),
            ));
        }
        k
    }

    fn values(&mut self, x: &[f64]) -> Result<Values> {
        let n = self.n_elements();
        let nv = self.n_vars();
        self.analyse(&x[..nv])?;
        let mut constraints = Vec::new();
        if self.formulation.mass_rule != MassRule::Free {
            let budget = self.formulation.mass_factor * self.reference_mass;
            constraints.push((self.mass_of_ratios(&x[..n]) - budget) / self.reference_mass);
        }
        for row in &self.constraint_rows {
            constraints.push(Self::constraint_value(
                row,
                self.value(&row.response, row.case),
            ));
        }
        if let Some(space) = &self.widths {
            for r in space.rows() {
                let (v, w) = (x[r.element], x[n + r.element]);
                constraints.push(r.v * v + r.w * w + r.w2 * w * w);
            }
        }
        let objective = match &self.layout {
            Layout::Direct { sign, terms } => {
                sign * terms
                    .iter()
                    .map(|&(j, s, w)| w * self.value(&self.formulation.objective.response, j) / s)
                    .sum::<f64>()
            }
            Layout::Bound {
                cost, differences, ..
            } => {
                for r in self.current_rows() {
                    let value = self.value(&r.response, r.case) / r.scale;
                    constraints.push(if r.upper {
                        x[r.aux] - value
                    } else {
                        value - x[r.aux]
                    });
                }
                for &(t, b, g) in differences {
                    constraints.push(x[t] - (x[b] - x[g]));
                }
                cost.iter().zip(&x[nv..]).map(|(c, a)| c * a).sum()
            }
        };
        Ok(Values {
            objective,
            constraints,
        })
    }

    fn accept(&mut self, x: &[f64]) -> Result<()> {
        let nv = self.n_vars();
        self.analyse(&x[..nv])?;
        self.accept_goal_shape();
        Ok(())
    }

    fn gradients(&mut self, x: &[f64]) -> Result<Gradients> {
        let n = self.n_elements();
        let nv = self.n_vars();
        self.analyse(&x[..nv])?;
        let dim = self.dimension();
        let design = self.design_of(&x[..nv])?;
        // ∂x_e/∂v_e: A_ref,e / (dA/dx)_e, or h_e/v_e with widths (A = b h at fixed b).
        let dx_dv: Vec<f64> = match &self.widths {
            Some(space) => (0..n).map(|e| space.d_depth_dv(x[e], design[e])).collect(),
            None => self.design_per_ratio(&design),
        };
        let mut jacobian = Vec::new();
        if self.formulation.mass_rule != MassRule::Free {
            let mut mass_row: Vec<f64> = self
                .element_mass_per_ratio
                .iter()
                .map(|m| m / self.reference_mass)
                .collect();
            mass_row.resize(dim, 0.0);
            jacobian.push(mass_row);
        }
        for row in self.constraint_rows.clone() {
            let g = self.ratio_gradient(&row.response, row.case, &dx_dv)?;
            let s = match row.relation {
                Relation::AtMost | Relation::Equal => 1.0 / row.bound,
                Relation::AtLeast => -1.0 / row.bound,
            };
            jacobian.push(g.into_iter().map(|v| v * s).collect());
        }
        if let Some(space) = &self.widths {
            for r in space.rows() {
                let mut row = vec![0.0; dim];
                row[r.element] = r.v;
                row[n + r.element] = r.w + 2.0 * r.w2 * x[n + r.element];
                jacobian.push(row);
            }
        }
        let objective = match self.layout.clone() {
            Layout::Direct { sign, terms } => {
                let mut total = vec![0.0; dim];
                let response = self.formulation.objective.response;
                for &(j, s, w) in &terms {
                    let g = self.ratio_gradient(&response, j, &dx_dv)?;
                    for (t, v) in total.iter_mut().zip(g) {
                        *t += sign * w * v / s;
                    }
                }
                total
            }
            Layout::Bound {
                cost, differences, ..
            } => {
                for r in self.current_rows() {
                    let g = self.ratio_gradient(&r.response, r.case, &dx_dv)?;
                    let mut row: Vec<f64> = if r.upper {
                        g.into_iter().map(|v| -v / r.scale).collect()
                    } else {
                        g.into_iter().map(|v| v / r.scale).collect()
                    };
                    row[r.aux] = if r.upper { 1.0 } else { -1.0 };
                    jacobian.push(row);
                }
                for &(t, b, g) in &differences {
                    let mut row = vec![0.0; dim];
                    row[t] = 1.0;
                    row[b] = -1.0;
                    row[g] = 1.0;
                    jacobian.push(row);
                }
                let mut o = vec![0.0; dim];
                o[nv..].copy_from_slice(&cost);
                o
            }
        };
        Ok(Gradients {
            objective,
            jacobian,
        })
    }

    /// The Lagrangian's Hessian where every nonlinear function of the program has one
    /// (frequencies, bandwidths, compliance and tip deflection under a tip force; mass and
    /// the bound form's rows are linear in the area ratios and auxiliary variables);
    /// `None` with width variables or any other response.
    fn lagrangian_hessian(
        &mut self,
        x: &[f64],
        objective_weight: f64,
        multipliers: &[f64],
    ) -> Result<Option<DMatrix<f64>>> {
        if self.widths.is_some() {
            return Ok(None);
        }
        let nv = self.n_vars();
        self.analyse(&x[..nv])?;
        let design = self.design_of(&x[..nv])?;
        // x_e(v) inverts v = A(x)/A_ref: x″ = −A_ref² A″(x)/A′(x)³ = −x′³ A″/A_ref, with A″
        // by a central difference of the analytic A′.
        let dx_dv = self.design_per_ratio(&design);
        let d2x_dv2: Vec<f64> = design
            .iter()
            .zip(&dx_dv)
            .zip(&self.reference_area)
            .map(|((&d, &xp), &a_ref)| {
                let step = 1e-4 * d;
                let d2a = (self.section.properties(d + step).d_area
                    - self.section.properties(d - step).d_area)
                    / (2.0 * step);
                -xp * xp * xp * d2a / a_ref
            })
            .collect();
        let dim = self.dimension();
        let mut total = DMatrix::<f64>::zeros(dim, dim);
        let mut terms: Vec<(Response, usize, f64)> = Vec::new();
        let mut index = usize::from(self.formulation.mass_rule != MassRule::Free);
        for row in &self.constraint_rows {
            let s = match row.relation {
                Relation::AtMost | Relation::Equal => 1.0 / row.bound,
                Relation::AtLeast => -1.0 / row.bound,
            };
            terms.push((row.response, row.case, multipliers[index] * s));
            index += 1;
        }
        match &self.layout {
            Layout::Direct {
                sign,
                terms: objective,
            } => {
                let response = self.formulation.objective.response;
                for &(j, s, w) in objective {
                    terms.push((response, j, objective_weight * sign * w / s));
                }
            }
            Layout::Bound { .. } => {
                for r in self.current_rows() {
                    let sign = if r.upper { -1.0 } else { 1.0 };
                    terms.push((r.response, r.case, multipliers[index] * sign / r.scale));
                    index += 1;
                }
            }
        }
        // Ask every term first: a response without a Hessian (a stress, a dynamic
        // response) makes the whole Lagrangian's unavailable, and the others' would be
        // computed for nothing.
        let unavailable = |(r, c, _): &(Response, usize, f64)| {
            *r != Response::Mass && !r.has_hessian(&self.analyses[*c])
        };
        if terms.iter().any(unavailable) {
            return Ok(None);
        }
        for (response, case, weight) in &terms {
            self.add_ratio_hessian(&mut total, (response, *case, *weight), &dx_dv, &d2x_dv2)?;
        }
        Ok(Some(total))
    }
}
