use super::flights::mark_deviation;
use super::*;

#[test]
fn a_band_row_passes_inside_it_and_a_documented_gap_deviates_without_failing() {
    let row = |ours: f64| check("§11.3", "max line tension", "x", 13.0, Some(ours), 0.0, "in", "N").within(7.0, 16.0);
    assert!(row(7.0).pass && row(16.0).pass && !row(6.99).pass && !row(f64::NAN).pass);
    let gap = row(6.66).deviation("README");
    assert!(!gap.pass && gap.accepted());
    // A passing row stays a pass; an unmarked failure fails.
    assert_eq!(row(10.0).deviation("README").known_deviation, None);
    assert!(!row(20.0).accepted());
    let table = format_table(&[row(10.0), gap, row(20.0)]);
    assert!(table.contains("7–16"), "{table}");
    assert!(table.contains("DEVIATES") && table.contains("FAIL"), "{table}");
    assert!(table.contains("1 passed, 1 failed, 1 deviates"), "{table}");
}

#[test]
fn a_deviation_is_marked_on_the_row_of_its_quantity_whatever_the_order_of_the_rows() {
    let tension = check("§11.3", MAX_LINE_TENSION, "x", 13.0, Some(20.0), 0.0, "in", "N").within(7.0, 16.0);
    let power = check("§11.3", "max line power", "x", 0.14, Some(9.0), 0.0, "in", "W").within(0.05, 3.0);
    for rows in [
        vec![tension.clone(), power.clone()],
        vec![power.clone(), tension.clone()],
    ] {
        let order: Vec<&str> = rows.iter().map(|r| r.quantity).collect();
        let marked = mark_deviation(rows.clone(), MAX_LINE_TENSION, "README");
        let by_key = |q: &str| marked.iter().find(|r| r.quantity == q).unwrap();
        assert_eq!(by_key(MAX_LINE_TENSION).known_deviation, Some("README"), "{order:?}");
        assert_eq!(by_key("max line power").known_deviation, None, "{order:?}");
        let kept: Vec<&str> = marked.iter().map(|r| r.quantity).collect();
        assert_eq!(kept, order, "the rows keep their order");
        assert!(format_table(&marked).contains("0 passed, 1 failed, 1 deviates"));
    }
    // A passing row of that quantity stays a pass.
    let passing = check("§11.3", MAX_LINE_TENSION, "x", 13.0, Some(10.0), 0.0, "in", "N").within(7.0, 16.0);
    assert_eq!(
        mark_deviation(vec![passing], MAX_LINE_TENSION, "README")[0].known_deviation,
        None
    );
}
