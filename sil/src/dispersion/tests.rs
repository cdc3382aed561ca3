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

#[test]
fn one_of_keeps_one_fault_table_per_run_each_as_often() {
    let source = "[scenario]\nname = \"f\"\ndescription = \"one fault of three\"\n\n\
        [[fault]]\ncomponent = \"nav_fix\"\nkind = \"off\"\nstart_s = 10.0\nduration_s = 5.0\n\n\
        [[fault]]\ncomponent = \"motor_left\"\nkind = \"stuck\"\nstart_s = 20.0\n\n\
        [[fault]]\ncomponent = \"gyro\"\nkind = \"noise\"\nfactor = 3.0\nstart_s = 30.0\n\n\
        [[dispersion]]\nkey = \"fault[1].start_s\"\ndistribution = \"uniform\"\nmin = 100.0\nmax = 200.0\n\n\
        [[dispersion]]\nkey = \"fault\"\ndistribution = \"one_of\"\n";
    let loaded = crate::scenario::parse(source, crate::scenario::ScenarioOrigin::File("f.toml".into())).unwrap();
    let resolved = resolve_all(&loaded.scenario).unwrap();
    assert_eq!(resolved[1].law, Law::OneOf { n: 3 });
    let mut counts = [0u32; 3];
    for run in 0..3000u64 {
        let (drawn, sc) = disperse(&loaded, &resolved, run);
        let sc = sc.unwrap();
        assert_eq!(sc.scenario.fault.len(), 1);
        let k = drawn[1].value as usize;
        assert_eq!((drawn[1].key.as_str(), drawn[1].nominal), ("fault", 3.0));
        counts[k] += 1;
        let kept = &sc.scenario.fault[0];
        assert_eq!(kept.component, loaded.scenario.fault[k].component);
        // The numeric dispersion of table 1 holds when it is the one kept.
        if k == 1 {
            assert!((100.0..200.0).contains(&kept.start_s) && kept.start_s == drawn[0].value);
        } else {
            assert_eq!(kept.start_s, loaded.scenario.fault[k].start_s);
        }
    }
    // 1000 each, σ ≈ 26.
    assert!(counts.iter().all(|&c| (900..1100).contains(&c)), "{counts:?}");
    // Mistakes: one_of on another key, a number on `fault`, parameters, no table.
    let bad = |extra: &str| {
        let s = format!("{}{extra}", &source[..source.find("[[dispersion]]").unwrap()]);
        crate::scenario::parse(&s, crate::scenario::ScenarioOrigin::File("f.toml".into()))
            .unwrap_err()
            .to_string()
    };
    let e = bad("[[dispersion]]\nkey = \"fault[0]\"\ndistribution = \"one_of\"\n");
    assert!(e.contains("write `key = \"fault\"`"), "{e}");
    let e = bad("[[dispersion]]\nkey = \"fault\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 1.0\n");
    assert!(e.contains("is not a number"), "{e}");
    let e = bad("[[dispersion]]\nkey = \"fault\"\ndistribution = \"one_of\"\nsigma = 1.0\n");
    assert!(e.contains("`sigma` does not apply to a one_of distribution"), "{e}");
    let none = "[scenario]\nname = \"f\"\ndescription = \"no fault\"\n[[dispersion]]\nkey = \"fault\"\ndistribution = \"one_of\"\n";
    let e = crate::scenario::parse(none, crate::scenario::ScenarioOrigin::File("f.toml".into()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no [[fault]] table to choose from"), "{e}");
    // A dispersed number that breaks its fault's rule fails the run, not the load.
    let s = format!(
        "{}[[dispersion]]\nkey = \"fault[2].factor\"\ndistribution = \"uniform\"\nmin = 0.5\nmax = 0.9\n",
        &source[..source.find("[[dispersion]]").unwrap()]
    );
    let l = crate::scenario::parse(&s, crate::scenario::ScenarioOrigin::File("f.toml".into())).unwrap();
    let r = resolve_all(&l.scenario).unwrap();
    let (_, sc) = disperse(&l, &r, 0);
    assert!(sc.unwrap_err().contains("factor"), "a factor below 1");
}
