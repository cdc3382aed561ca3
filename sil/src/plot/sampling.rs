//! Sampling of the series (split at NaN, min/max-thinned) and the text of ticks and
//! captions.

use super::figure::{Pt, CAPTION_LINE_CHARS};
use super::MAX_POINTS_PER_LINE;

/// Runs of finite points; a new run after a non-finite point or (with `jump`) where y
/// changes by more than `jump`.
pub(super) fn split_finite(points: impl IntoIterator<Item = Pt>, jump: Option<f64>) -> Vec<Vec<Pt>> {
    let mut runs: Vec<Vec<Pt>> = vec![Vec::new()];
    for p in points {
        let finite = p.0.is_finite() && p.1.is_finite();
        let Some(run) = runs.last_mut() else { break };
        if !finite {
            if !run.is_empty() {
                runs.push(Vec::new());
            }
            continue;
        }
        let wrapped = match (jump, run.last()) {
            (Some(j), Some(last)) => (p.1 - last.1).abs() > j,
            _ => false,
        };
        if wrapped {
            runs.push(vec![p]);
        } else {
            run.push(p);
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// Thin every run so that all together keep about [`MAX_POINTS_PER_LINE`] points.
pub(super) fn thin(runs: Vec<Vec<Pt>>) -> Vec<Vec<Pt>> {
    let total: usize = runs.iter().map(Vec::len).sum();
    if total <= MAX_POINTS_PER_LINE {
        return runs;
    }
    runs.into_iter()
        .map(|r| {
            let budget = (MAX_POINTS_PER_LINE * r.len() / total).max(4);
            min_max(&r, budget)
        })
        .collect()
}

/// At most about `budget` points: per bucket the minimum and the maximum, in order; the
/// first and the last point always.
fn min_max(run: &[Pt], budget: usize) -> Vec<Pt> {
    let buckets = (budget / 2).max(1);
    if run.len() <= budget {
        return run.to_vec();
    }
    let size = run.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    if let Some(first) = run.first() {
        out.push(*first);
    }
    for chunk in run.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    if let Some(last) = run.last() {
        out.push(*last);
    }
    out
}

/// Every k-th point so that at most about `max` remain; the first and the last always.
pub(super) fn stride<T: Copy>(run: &[T], max: usize) -> Vec<T> {
    if run.len() <= max || max < 2 {
        return run.to_vec();
    }
    let k = run.len().div_ceil(max - 1);
    let mut out: Vec<T> = run.iter().step_by(k).copied().collect();
    if !(run.len() - 1).is_multiple_of(k) {
        if let Some(last) = run.last() {
            out.push(*last);
        }
    }
    out
}

/// Caption text broken into lines of at most [`CAPTION_LINE_CHARS`] characters.
pub(super) fn wrap_text(text: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > CAPTION_LINE_CHARS {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Tick label: at most 4 decimals, no trailing zeros; exponent form for tiny or huge
/// values; 0 for a rounding residue (below 1e-9 of the axis span).
pub(super) fn tick(v: f64, span: f64) -> String {
    let v = if v.abs() < 1e-9 * span.abs() { 0.0 } else { v };
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        return format!("{v:.2e}");
    }
    let s = format!("{v:.4}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    };
    if s == "-0" {
        "0".to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_and_thin() {
        let pts = vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)];
        assert_eq!(
            split_finite(pts, None),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
        let wrap = vec![(0.0, 170.0), (1.0, 179.0), (2.0, -178.0)];
        assert_eq!(split_finite(wrap, Some(180.0)).len(), 2);
        let long: Vec<Pt> = (0..100_000).map(|i| (f64::from(i), f64::from(i % 7))).collect();
        let t = min_max(&long, 1000);
        assert!(t.len() <= 1004, "{}", t.len());
        assert_eq!(t.first(), long.first());
        assert_eq!(t.last(), long.last());
        assert!(t.iter().any(|p| p.1 == 6.0) && t.iter().any(|p| p.1 == 0.0));
        let s = stride(&long, 1000);
        assert!(s.len() <= 1001 && s.last() == long.last());
    }

    #[test]
    fn ticks() {
        assert_eq!(tick(40000.0, 1e4), "40000");
        assert_eq!(tick(0.1, 1.0), "0.1");
        assert_eq!(tick(-0.0, 1.0), "0");
        assert_eq!(tick(-1.11e-16, 1.0), "0");
        assert_eq!(tick(2.5e-5, 1e-4), "2.50e-5");
    }
}
