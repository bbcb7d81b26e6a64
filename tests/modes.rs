//! Defining identities of the assembled matrices and the computed modes.

mod common;
use common::*;
use linkopt::fem::*;
use nalgebra::DMatrix;

fn to_matrix(rows: Vec<Vec<f64>>) -> DMatrix<f64> {
    let n = rows.len();
    DMatrix::from_fn(n, n, |i, j| rows[i][j])
}

fn supports() -> Vec<Support> {
    vec![
        Support::Clamped,
        Support::Hub {
            hub: thesis_hub(),
            joint: None,
        },
        Support::Hub {
            hub: thesis_hub(),
            joint: Some(Joint {
                stiffness_nm_per_rad: 40.0,
                rotor: Rotor::Fixed,
            }),
        },
        Support::Hub {
            hub: thesis_hub(),
            joint: Some(Joint {
                stiffness_nm_per_rad: 40.0,
                rotor: Rotor::Free {
                    inertia_kg_m2: 0.01,
                },
            }),
        },
    ]
}

fn payload() -> Payload {
    Payload {
        mass_kg: 0.03,
        inertia_kg_m2: 2e-5,
        offset_m: 0.02,
    }
}

#[test]
fn matrices_are_symmetric_and_k_has_the_right_null_space() {
    let expected_zero_modes = [0, 1, 0, 1];
    for (support, zeros) in supports().into_iter().zip(expected_zero_modes) {
        let system =
            System::new(&Model::new(thesis_link(10), support, payload()).unwrap()).unwrap();
        let k = to_matrix(system.dense_stiffness());
        let m = to_matrix(system.dense_mass());
        assert_eq!(k, k.transpose(), "{support:?}");
        assert!((&m - m.transpose()).abs().max() <= 1e-18, "{support:?}");
        let mut ek: Vec<f64> = k.clone().symmetric_eigenvalues().iter().copied().collect();
        ek.sort_by(f64::total_cmp);
        let scale = ek.last().copied().unwrap();
        let n_zero = ek.iter().filter(|&&v| v.abs() <= 1e-12 * scale).count();
        assert_eq!(n_zero, zeros, "{support:?}: {ek:?}");
        assert!(
            ek[zeros] > 1e-12 * scale,
            "{support:?}: K is not semi-definite"
        );
        assert!(
            m.clone().symmetric_eigenvalues().min() > 0.0,
            "M must be positive definite"
        );
        assert_eq!(system.rigid_modes().len(), zeros);
        for r in system.rigid_modes() {
            let kr = &k * nalgebra::DVector::from_column_slice(r);
            assert_eq!(kr.abs().max(), 0.0, "rigid mode is exact");
        }
    }
}

#[test]
fn modes_satisfy_the_eigen_equation_and_are_mass_orthonormal() {
    for support in supports() {
        let (system, modes) = modes_of(thesis_link(20), support, payload(), 4);
        let k = to_matrix(system.dense_stiffness());
        let m = to_matrix(system.dense_mass());
        let phi: Vec<nalgebra::DVector<f64>> = modes
            .shapes
            .iter()
            .map(|s| nalgebra::DVector::from_column_slice(s))
            .collect();
        for (i, (l, p)) in modes.eigenvalues.iter().zip(&phi).enumerate() {
            let kp = &k * p;
            let mp = &m * p;
            let residual = (&kp - &mp * *l).norm();
            let scale = kp.norm().max(l.abs() * mp.norm()).max(1e-30);
            assert!(
                residual <= 1e-9 * scale,
                "{support:?} mode {i}: {:e}",
                residual / scale
            );
            for (j, q) in phi.iter().enumerate() {
                let mij = q.dot(&mp);
                let expect = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (mij - expect).abs() <= 1e-11,
                    "{support:?} ({i}, {j}): {mij}"
                );
            }
        }
        // Rigid-body modes come out at exactly 0 Hz and ahead of the elastic modes.
        for l in &modes.eigenvalues[..modes.rigid_body_modes] {
            assert_eq!(*l, 0.0);
        }
        assert!(modes.elastic_eigenvalues()[0] > 1.0);
        assert_eq!(modes.shapes.len(), modes.rigid_body_modes + 4);
    }
}

#[test]
fn free_rotor_tends_to_the_fixed_rotor_as_its_inertia_grows() {
    let joint = |rotor| Support::Hub {
        hub: thesis_hub(),
        joint: Some(Joint {
            stiffness_nm_per_rad: 40.0,
            rotor,
        }),
    };
    let (_, fixed) = modes_of(thesis_link(20), joint(Rotor::Fixed), Payload::default(), 3);
    let (_, heavy) = modes_of(
        thesis_link(20),
        joint(Rotor::Free { inertia_kg_m2: 1e6 }),
        Payload::default(),
        4,
    );
    // The heavy rotor adds one rigid-body mode; the elastic ones approach the fixed case.
    assert_eq!(heavy.rigid_body_modes, 1);
    assert_eq!(fixed.rigid_body_modes, 0);
    for (a, b) in fixed.eigenvalues.iter().zip(heavy.elastic_eigenvalues()) {
        assert!(rel(*b, *a) <= 1e-5, "{a} {b}");
    }
}

#[test]
fn hub_system_frequency_rises_with_hub_inertia() {
    // A heavier hub moves less: the system frequency tends to the clamped one from above.
    let mut last = f64::INFINITY;
    for j in [0.001, 0.003, 0.03, 3.0] {
        let (_, m) = modes_of(
            thesis_link(20),
            Support::Hub {
                hub: Hub {
                    inertia_kg_m2: j,
                    radius_m: 0.015,
                },
                joint: None,
            },
            Payload::default(),
            1,
        );
        let f = m.elastic_frequencies_hz()[0];
        assert!(f < last);
        last = f;
    }
    let (_, c) = modes_of(thesis_link(20), Support::Clamped, Payload::default(), 1);
    assert!(last > c.elastic_frequencies_hz()[0]);
}

#[test]
fn modal_assurance_criterion_tells_modes_apart() {
    use linkopt::analysis::modal::mac;
    let (system, modes) = modes_of(thesis_link(20), Support::Clamped, Payload::default(), 3);
    let s = modes.elastic_shapes();
    assert!((mac(&system, &s[0], &s[0]) - 1.0).abs() < 1e-14);
    assert!(mac(&system, &s[0], &s[1]) < 1e-20);
    let scaled: Vec<f64> = s[1].iter().map(|v| -3.0 * v).collect();
    assert!((mac(&system, &s[1], &scaled) - 1.0).abs() < 1e-14);
}
