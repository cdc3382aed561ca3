use nalgebra::{SMatrix, SVector};
use plant::model::{EvalInputs, Model, State, STATE_LEN};
use plant::{InitialState, Plant, PlantParams};
fn main() {
    let p = PlantParams::default();
    let mut plant = Plant::new(&p, &InitialState::default(), 1, 0.01).unwrap();
    let model = Model::new(&p);
    for target_h in [39000.0, 20000.0, 100.0] {
        while plant.state().altitude_m() > target_h {
            plant.step().unwrap();
        }
        let x0 = *plant.state();
        let v0 = x0.to_vector();
        let u = EvalInputs::default();
        let (f0, _) = model.derivatives(&x0, &u).unwrap();
        let mut j = SMatrix::<f64, STATE_LEN, STATE_LEN>::zeros();
        for i in 0..STATE_LEN {
            let h = 1e-6 * (1.0 + v0[i].abs());
            let mut v = v0;
            v[i] += h;
            let (f1, _) = model.derivatives(&State::from_vector(&v), &u).unwrap();
            j.set_column(i, &((f1 - f0) / h));
        }
        let ev = j.complex_eigenvalues();
        let mut evs: Vec<_> = ev.iter().map(|c| (c.re, c.im, c.norm())).collect();
        evs.sort_by(|a, b| b.2.partial_cmp(&a.2).unwrap());
        println!(
            "h={target_h}: {:?}",
            &evs[..8]
                .iter()
                .map(|e| format!("{:.2}{:+.2}i", e.0, e.1))
                .collect::<Vec<_>>()
        );
        let _ = SVector::<f64, 3>::zeros();
    }
}
