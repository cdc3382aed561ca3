use super::draw::standard_normal;
use super::*;
use crate::scenario::Scenario;

#[test]
fn paths_parse() {
    assert_eq!(
        parse_path("initial.velocity_ned_mps[2]").unwrap(),
        vec![
            PathSegment::Key("initial".into()),
            PathSegment::Key("velocity_ned_mps".into()),
            PathSegment::Index(2)
        ]
    );
    assert!(parse_path("a..b").is_err());
    assert!(parse_path("a[x]").is_err());
    assert!(parse_path("a[1").is_err());
    assert!(parse_path("").is_err());
}

#[test]
fn every_builtin_round_trips_through_its_value_tree() {
    for (name, _) in crate::scenario::builtins() {
        let loaded = crate::scenario::load(name).unwrap();
        let tree = nominal_tree(&loaded.scenario).unwrap();
        let back: Scenario = tree.try_into().unwrap();
        // The tree leaves the dispersions out (it is what each run flies).
        let nominal = Scenario {
            dispersion: Vec::new(),
            ..loaded.scenario.clone()
        };
        assert_eq!(back, nominal, "{name}");
    }
}

#[test]
fn standard_normal_has_unit_moments() {
    let mut rng = rng_for_run(1);
    let n = 20_000;
    let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    assert!(mean.abs() < 0.03, "{mean}");
    assert!((var.sqrt() - 1.0).abs() < 0.02, "{var}");
}
