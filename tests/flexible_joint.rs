//! The flexible link on a flexible joint of Reddy et al. 2014: Table 1 through the characteristic
//! equation and through the finite-element model, and the sensitivity index S_k.

mod common;
use common::*;
use linkopt::analysis::analytic::LinkParameters;
use linkopt::fem::*;

const KK: [f64; 5] = [0.0, 1.0, 20.0, 100.0, f64::INFINITY];

/// Reddy et al. 2014, Table 1 (K_ih = K_mp = K_ip = 0), one row per mode, columns as in `KK`.
///
/// The printed mode-2 entry for K_k = 20, 4.35127, is a misprint: the characteristic
/// equation and the FE model both give 4.51272 (the printed value also breaks the table's
/// monotone rise with K_k only if read as 4.35; 4.5127 fits between 4.0311 and 4.6497).
const TABLE1: [[f64; 5]; 4] = [
    [0.0, 1.2479, 1.7912, 1.8568, 1.8751],
    [3.9266, 4.0311, 4.51272, 4.6497, 4.6941],
    [7.0686, 7.1341, 7.5863, 7.7827, 7.8548],
    [10.210, 10.2566, 10.6609, 10.8976, 10.9955],
];

/// Half a unit in the last printed digit of a table entry.
fn printed_tolerance(v: f64) -> f64 {
    let s = format!("{v}");
    let decimals = s.split('.').nth(1).map_or(0, |d| d.len()) as i32;
    0.5 * 10f64.powi(-decimals) + 1e-12
}

#[test]
fn table1_from_the_characteristic_equation() {
    for (j, &kk) in KK.iter().enumerate() {
        let roots = LinkParameters::on_spring(kk).roots(4).unwrap();
        for (mode, root) in roots.iter().enumerate() {
            let printed = TABLE1[mode][j];
            assert!(
                (root - printed).abs() <= printed_tolerance(printed),
                "K_k = {kk}, mode {}: {root} vs {printed}",
                mode + 1
            );
        }
    }
    // The misprinted entry itself, to show it is not merely rounded differently.
    let root = LinkParameters::on_spring(20.0).roots(2).unwrap()[1];
    assert!((root - 4.35127).abs() > 0.1);
}

#[test]
fn classic_limits_are_exact() {
    let pinned = LinkParameters::on_spring(0.0).roots(4).unwrap();
    for (r, exact) in pinned
        .iter()
        .zip([0.0, 3.926602312, 7.068582745, 10.21017612])
    {
        assert!((r - exact).abs() <= 1e-8, "{r}");
    }
    let clamped = LinkParameters::on_spring(f64::INFINITY).roots(4).unwrap();
    for (r, exact) in clamped.iter().zip(CLAMPED_ROOTS) {
        // Brent's method on the scaled determinant: a few ulps of noise times cosh γ.
        assert!((r - exact).abs() <= 1e-10, "{r}");
    }
}

/// FE roots γ of the link on a root spring (rotor fixed, no hub radius or inertia).
fn fe_roots(kk: f64, hub_inertia_ratio: f64, n: usize) -> Vec<f64> {
    let link = thesis_link(n);
    let (ei, ra) = beam_constants(&link);
    let l = 0.75;
    let hub = Hub {
        inertia_kg_m2: hub_inertia_ratio * ra * l * l * l / 3.0,
        radius_m: 0.0,
    };
    let joint = (kk > 0.0).then(|| Joint {
        stiffness_nm_per_rad: kk * ei / l,
        rotor: Rotor::Fixed,
    });
    let (_, modes) = modes_of(
        link.clone(),
        Support::Hub { hub, joint },
        Payload::default(),
        4,
    );
    let mut out: Vec<f64> = vec![0.0; modes.rigid_body_modes];
    out.extend(
        modes
            .elastic_eigenvalues()
            .iter()
            .map(|&lam| (lam * ra * l.powi(4) / ei).powf(0.25)),
    );
    out.truncate(4);
    out
}

#[test]
fn table1_from_the_finite_element_model() {
    for &kk in &KK[..4] {
        let analytic = LinkParameters::on_spring(kk).roots(4).unwrap();
        let fe = fe_roots(kk, 0.0, 200);
        for (a, f) in analytic.iter().zip(&fe) {
            let err = if *a == 0.0 { *f } else { rel(*f, *a) };
            assert!(err <= 2e-8, "K_k = {kk}: FE {f} vs {a}");
        }
    }
}

#[test]
fn hub_inertia_roots_agree_between_the_two_models() {
    // Reddy et al.'s Tables 2 and 4 contradict the K_k → ∞ limit (a clamped root cannot depend on
    // hub inertia), so the FE model is the check here, not the printed values.
    for (kk, kih) in [(0.0, 0.05), (20.0, 0.05), (1.0, 0.1), (0.1, 10.0)] {
        let analytic = LinkParameters {
            hub_inertia: kih,
            ..LinkParameters::on_spring(kk)
        }
        .roots(4)
        .unwrap();
        let fe = fe_roots(kk, kih, 200);
        for (a, f) in analytic.iter().zip(&fe) {
            let err = if *a == 0.0 { *f } else { rel(*f, *a) };
            assert!(err <= 2e-8, "K_k = {kk}, K_ih = {kih}: FE {f} vs {a}");
        }
    }
}

#[test]
fn sensitivity_index_matches_differences_of_the_roots() {
    for (kk, kih) in [(1.0, 0.05), (20.0, 0.05), (100.0, 0.0), (5.0, 0.5)] {
        let params = |k: f64| LinkParameters {
            hub_inertia: kih,
            ..LinkParameters::on_spring(k)
        };
        let roots = params(kk).roots(4).unwrap();
        let h = 1e-4 * kk;
        let up = params(kk + h).roots(4).unwrap();
        let down = params(kk - h).roots(4).unwrap();
        for m in 0..4 {
            let fd = kk / roots[m] * (up[m] - down[m]) / (2.0 * h);
            let s = params(kk).joint_sensitivity(roots[m]);
            assert!(
                (s - fd).abs() <= 1e-6 * s.abs() + 1e-8,
                "K_k = {kk}, mode {m}: {s} vs {fd}"
            );
        }
    }
    // Limits: 1/4 for the rigid-body root of a vanishing spring, 0 for a clamped root.
    let p = LinkParameters::on_spring(1e-8);
    let g = p.roots(1).unwrap()[0];
    assert!((p.joint_sensitivity(g) - 0.25).abs() <= 1e-6);
    assert_eq!(LinkParameters::on_spring(0.0).joint_sensitivity(0.0), 0.25);
    let c = LinkParameters::on_spring(f64::INFINITY);
    assert_eq!(c.joint_sensitivity(CLAMPED_ROOTS[0]), 0.0);
}
