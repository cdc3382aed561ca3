use super::error::{closest_name, levenshtein};
use super::position::{glob, line_column};
use super::*;

#[test]
fn glob_matches() {
    assert!(glob("*", "cd0"));
    assert!(glob("*_euler_deg", "canopy_euler_deg"));
    assert!(!glob("*_euler_deg", "canopy_rates_dps"));
    assert!(glob("span_m", "span_m"));
    assert!(!glob("span_m", "span_mm"));
}

#[test]
fn names_are_safe_path_components() {
    for ok in ["ballistic", "blast_of_wind", "a.b-c_2", "X"] {
        assert!(is_safe_name(ok), "{ok}");
    }
    for bad in ["", "/abs/x", "../../x", "a/b", "..", ".hidden", "a b", "a\\b", "é"] {
        assert!(!is_safe_name(bad), "{bad}");
    }
    for (name, _) in builtins() {
        assert!(is_safe_name(name), "built-in {name}");
    }
}

#[test]
fn the_closest_builtin_is_suggested_for_a_typo() {
    assert_eq!(levenshtein("", "abc"), 3);
    assert_eq!(levenshtein("kitten", "sitting"), 3);
    assert_eq!(levenshtein("blast_of_wnd", "blast_of_wind"), 1);
    let names: Vec<String> = builtins().iter().map(|(n, _)| (*n).to_owned()).collect();
    assert_eq!(closest_name("blast_of_wnd", &names), Some("blast_of_wind"));
    assert_eq!(closest_name("dir/balistic.toml", &names), Some("ballistic"));
    assert_eq!(closest_name("something_else_entirely", &names), None);
}

#[test]
fn the_stop_time_cap_is_the_one_stated() {
    assert_eq!(format!("(0, {MAX_TIME_S_LIMIT:e}]"), "(0, 1e6]");
    let rule = |t| StopRule {
        max_time_s: t,
        stop_at_touchdown: true,
    };
    assert!(rule(MAX_TIME_S_LIMIT).validate().is_ok());
    assert!(rule(MAX_TIME_S_LIMIT * 1.000_001).validate().is_err());
}

#[test]
fn line_columns() {
    let s = "a\nbc\n§x";
    assert_eq!(line_column(s, 0), (1, 1));
    assert_eq!(line_column(s, 3), (2, 2));
    assert_eq!(line_column(s, s.len() - 1), (3, 2));
    assert_eq!(line_column(s, 1000), (3, 3));
}
