//! Every bad input gets an error that names the file, the field and the reason.

use linkopt::spec::Problem;
use linkopt::Error;

const GOOD: &str = r#"
[link]
length_m = 0.75
elements = 20
[link.material]
youngs_modulus_pa = 71.1e9
density_kg_m3 = 2710.0
[link.section]
kind = "solid-circular"
diameter_m = 0.010
[hub]
inertia_kg_m2 = 0.003
radius_m = 0.015
[payload]
ratios = [0.0, 0.2]
"#;

/// Parse `text` as file "bad.toml" and return the error message.
fn error_of(text: &str) -> String {
    match Problem::from_toml(text, "bad.toml") {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => {
            assert!(!matches!(e, Error::Io { .. }));
            e.to_string()
        }
    }
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    assert!(msg.starts_with("bad.toml"), "no file name: {msg}");
    for p in parts {
        assert!(msg.contains(p), "`{msg}` does not mention `{p}`");
    }
}

#[test]
fn the_good_file_parses() {
    let p = Problem::from_toml(GOOD, "good.toml").unwrap();
    assert_eq!(p.link.n_elements(), 20);
    assert_eq!(p.payloads.len(), 2);
}

#[test]
fn unknown_field() {
    let msg = error_of(&GOOD.replace("length_m = 0.75", "length_m = 0.75\nlenght = 1.0"));
    assert_mentions(&msg, &["unknown field", "lenght", "line"]);
    let msg = error_of(&format!("{GOOD}\n[optimize]\nx = 1\n"));
    assert_mentions(&msg, &["unknown field", "optimize"]);
}

#[test]
fn missing_field() {
    let msg = error_of(&GOOD.replace("density_kg_m3 = 2710.0", ""));
    assert_mentions(&msg, &["missing field", "density_kg_m3"]);
    let msg = error_of(&GOOD.replace("diameter_m = 0.010", ""));
    assert_mentions(&msg, &["link.section.diameter_m", "missing"]);
}

#[test]
fn non_positive_values() {
    for (from, to, field) in [
        ("length_m = 0.75", "length_m = -0.75", "link.length_m"),
        ("length_m = 0.75", "length_m = 0.0", "link.length_m"),
        (
            "youngs_modulus_pa = 71.1e9",
            "youngs_modulus_pa = 0.0",
            "link.material.youngs_modulus_pa",
        ),
        (
            "density_kg_m3 = 2710.0",
            "density_kg_m3 = -1.0",
            "link.material.density_kg_m3",
        ),
        (
            "diameter_m = 0.010",
            "diameter_m = -0.01",
            "link.section.diameter_m",
        ),
        (
            "diameter_m = 0.010",
            "diameter_m = 0.0",
            "link.section.diameter_m",
        ),
    ] {
        let msg = error_of(&GOOD.replace(from, to));
        assert_mentions(&msg, &[field, "positive"]);
    }
}

#[test]
fn zero_elements() {
    let msg = error_of(&GOOD.replace("elements = 20", "elements = 0"));
    assert_mentions(&msg, &["link.elements", "at least 1"]);
}

#[test]
fn negative_payload() {
    let msg = error_of(&GOOD.replace("ratios = [0.0, 0.2]", "ratios = [0.0, -0.2]"));
    assert_mentions(&msg, &["payload.ratios[1]", "negative"]);
    let msg = error_of(&GOOD.replace("ratios = [0.0, 0.2]", "masses_kg = [-1.0]"));
    assert_mentions(&msg, &["payload.masses_kg[0]", "negative"]);
}

#[test]
fn not_a_number() {
    for (from, to, field) in [
        ("length_m = 0.75", "length_m = nan", "link.length_m"),
        (
            "diameter_m = 0.010",
            "diameter_m = nan",
            "link.section.diameter_m",
        ),
        ("ratios = [0.0, 0.2]", "ratios = [nan]", "payload.ratios[0]"),
        (
            "inertia_kg_m2 = 0.003",
            "inertia_kg_m2 = inf",
            "hub.inertia_kg_m2",
        ),
        (
            "youngs_modulus_pa = 71.1e9",
            "youngs_modulus_pa = nan",
            "link.material.youngs_modulus_pa",
        ),
    ] {
        let msg = error_of(&GOOD.replace(from, to));
        assert_mentions(&msg, &[field, "finite"]);
    }
}

#[test]
fn contradictory_or_inconsistent_values() {
    let msg = error_of(&GOOD.replace(
        "elements = 20",
        "elements = 2\nelement_lengths_m = [0.3, 0.45]",
    ));
    assert_mentions(&msg, &["link.elements", "either"]);
    let msg = error_of(&GOOD.replace("elements = 20", "element_lengths_m = [0.3, 0.4]"));
    assert_mentions(&msg, &["link.element_lengths_m", "add up"]);
    let msg = error_of(&GOOD.replace("diameter_m = 0.010", "diameters_m = [0.01, 0.01]"));
    assert_mentions(
        &msg,
        &["link.section.diameters_m", "2 values for 20 elements"],
    );
    let msg = error_of(&GOOD.replace(
        "kind = \"solid-circular\"\ndiameter_m = 0.010",
        "kind = \"hollow-circular\"\nouter_diameter_m = 0.010\nwall_thickness_m = 0.006",
    ));
    assert_mentions(&msg, &["outer_diameter_m", "wall thickness"]);
    let msg = error_of(&format!(
        "{GOOD}\n[joint]\nstiffness_nm_per_rad = 0.0\nrotor = \"fixed\"\n"
    ));
    assert_mentions(&msg, &["joint.stiffness_nm_per_rad", "positive"]);
    let msg = error_of(&format!(
        "{GOOD}\n[joint]\nstiffness_nm_per_rad = 10.0\nrotor = \"free\"\n"
    ));
    assert_mentions(&msg, &["joint.rotor_inertia_kg_m2", "missing"]);
    let msg = error_of(&GOOD.replace("kind = \"solid-circular\"", "kind = \"triangular\""));
    assert_mentions(&msg, &["unknown variant", "triangular"]);
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let e = Problem::from_path(std::path::Path::new("problems/no-such-file.toml")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }));
    assert!(e.to_string().contains("problems/no-such-file.toml"));
}

#[test]
fn contradictory_supports() {
    let with = |s: &str| format!("{GOOD}\n[supports]\n{s}\n");
    for (text, parts) in [
        ("root = \"welded\"", vec!["unknown variant", "welded"]),
        ("tip = \"roller\"", vec!["unknown variant", "roller"]),
        (
            "tip_stiffness = 3.0",
            vec!["unknown field", "tip_stiffness"],
        ),
        (
            "root_spring_nm_per_rad = 5.0",
            vec!["supports.root_spring_nm_per_rad", "pinned"],
        ),
        (
            "tip = \"pinned\"\ntip_spring_n_per_m = 5.0",
            vec!["supports.tip_spring_n_per_m", "tip = \"spring\""],
        ),
        (
            "tip = \"spring\"",
            vec!["supports.tip_spring_n_per_m", "positive"],
        ),
        (
            "tip = \"spring\"\ntip_spring_n_per_m = -5.0",
            vec!["supports.tip_spring_n_per_m", "negative"],
        ),
        (
            "root = \"pinned\"\nroot_spring_nm_per_rad = nan",
            vec!["supports.root_spring_nm_per_rad", "finite"],
        ),
    ] {
        assert_mentions(&error_of(&with(text)), &parts);
    }
    // A static response on a held tip, which carries the tip force itself.
    let problem = Problem::from_toml(
        &with("tip = \"pinned\"\n[optimise]\nobjective = \"min-tip-deflection\"\nmass = \"equal\""),
        "bad.toml",
    )
    .unwrap();
    let msg = problem
        .design_problem()
        .unwrap_err()
        .in_file("bad.toml")
        .to_string();
    assert_mentions(&msg, &["optimise.objective", "tip_deflection", "held tip"]);
    // A column on a pinned root with a free tip turns freely: no buckling load.
    let msg = error_of(&format!(
        "{}\n[supports]\nroot = \"pinned\"\n",
        GOOD.replace("[hub]", "[analysis]\nbuckling_tip_load_n = 10.0\n[hub]")
    ));
    assert_mentions(&msg, &["analysis.buckling_tip_load_n", "pinned root"]);
}

#[test]
fn payload_cases_beyond_the_memory_are_refused_before_the_optimisation_runs() {
    // A million listed payload ratios at 20 elements: about 110 GB to optimise.
    let ratios: Vec<String> = (0..1_000_000)
        .map(|i| format!("{}", i as f64 * 2e-7))
        .collect();
    let text = format!(
        "{}\n[optimise]\nobjective = \"max-frequency\"\nconfiguration = \"beam\"\nmode = 1\n\
         payload_ratios = [{}]\n",
        GOOD.replace("[payload]\nratios = [0.0, 0.2]\n", ""),
        ratios.join(",")
    );
    let problem = Problem::from_toml(&text, "bad.toml").unwrap();
    let msg = problem.design_problem().unwrap_err().to_string();
    assert_mentions(
        &msg,
        &["optimise.payload_ratios", "1000000 payload cases", "memory"],
    );
}
