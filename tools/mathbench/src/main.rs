//! libm vs micromath for the f32 functions the fsw calls (docs/micromath.md).
//!
//! * On thumbv7em-none-eabihf (QEMU mps2-an386, Cortex-M4F): every benchmark calls its
//!   function once per input between two marks of its own, `mb_<k>_begin` / `mb_<k>_end`
//!   (k = index in [`BENCHES`]); the QEMU plugin tools/qemu-insn-per-tick.c, given one
//!   pair's addresses, counts the instructions between them per call. Bench 0 is the
//!   identity (the marks, loading the input, storing the result): subtract its median.
//!   `bash tools/mathbench/run.sh` builds it and runs QEMU once per bench.
//! * On the host (run.sh too: `cargo run --release`): the accuracy of both against f64
//!   (Rust's std) over the input range each fsw call site sees: max |error| and max
//!   relative error over a dense sweep.
#![cfg_attr(target_os = "none", no_std, no_main)]

use core::f32::consts::PI;
#[cfg(not(target_os = "none"))]
use core::f32::consts::FRAC_PI_2;
use micromath::F32Ext;

/// One function under test: its name, the two implementations (f32 -> f32; two-argument
/// and two-result functions are folded into one value so every bench has one shape) and
/// the input range of the instruction count on the M4.
pub struct Bench {
    pub name: &'static str,
    pub f: fn(f32) -> f32,
    pub lo: f32,
    pub hi: f32,
}

// Two-argument functions take their second argument from the first by a fixed rotation
// (atan2: the point (sin-like, cos-like) of a circle of radius 3 at angle x, hypot: legs
// x and 0.7 x + 1), so one sweep of x covers all four quadrants / a range of ratios.
fn y_of(x: f32) -> f32 {
    3.0 * (x - 0.3)
}
fn x_of(x: f32) -> f32 {
    3.0 - 0.9 * x * x
}

macro_rules! benches {
    ($( $name:literal, $lo:expr, $hi:expr, |$x:ident| $body:expr; )*) => {
        pub const BENCHES: &[Bench] = &[ $( Bench { name: $name, f: { fn f($x: f32) -> f32 { $body } f }, lo: $lo, hi: $hi }, )* ];
    };
}

benches! {
    "identity",          -PI, PI,  |x| x;
    "libm::sincosf",     -PI, PI,  |x| { let (s, c) = libm::sincosf(x); s + c };
    "micromath sin_cos", -PI, PI,  |x| { let (s, c) = F32Ext::sin_cos(x); s + c };
    "libm::sinf",        -PI, PI,  |x| libm::sinf(x);
    "micromath sin",     -PI, PI,  |x| F32Ext::sin(x);
    "libm::cosf",        -PI, PI,  |x| libm::cosf(x);
    "micromath cos",     -PI, PI,  |x| F32Ext::cos(x);
    "libm::expf",        -20.0, 20.0, |x| libm::expf(x);
    "micromath exp",     -20.0, 20.0, |x| F32Ext::exp(x);
    "libm::sqrtf",       0.0, 1.0e4, |x| libm::sqrtf(x);
    "micromath sqrt",    0.0, 1.0e4, |x| F32Ext::sqrt(x);
    "libm::atan2f",      -1.0, 1.6, |x| libm::atan2f(y_of(x), x_of(x));
    "micromath atan2",   -1.0, 1.6, |x| F32Ext::atan2(y_of(x), x_of(x));
    "libm::asinf",       -0.95, 0.95, |x| libm::asinf(x);
    "micromath asin",    -0.95, 0.95, |x| F32Ext::asin(x);
    "libm::atanf",       -10.0, 10.0, |x| libm::atanf(x);
    "micromath atan",    -10.0, 10.0, |x| F32Ext::atan(x);
    "libm::hypotf",      -50.0, 50.0, |x| libm::hypotf(x, 0.7 * x + 1.0);
    "micromath hypot",   -50.0, 50.0, |x| F32Ext::hypot(x, 0.7 * x + 1.0);
}

/// Inputs per bench on the M4.
pub const CALLS: usize = 1000;

/// Input `i` of `CALLS` over [lo, hi]: an irregular sweep (golden-ratio sequence), so
/// that branchy code sees its paths in their natural mix.
pub fn input(b: &Bench, i: usize) -> f32 {
    let u = (i as f32 * 0.618_034).fract_part();
    b.lo + (b.hi - b.lo) * u
}

trait FractPart {
    fn fract_part(self) -> f32;
}
impl FractPart for f32 {
    fn fract_part(self) -> f32 {
        self - libm::floorf(self)
    }
}

#[cfg(target_os = "none")]
mod m4 {
    use super::{input, BENCHES, CALLS};
    use core::hint::black_box;
    use cortex_m_rt::entry;
    use cortex_m_semihosting::{debug, hprintln};

    #[no_mangle]
    static mut MB_MARK: u32 = 0;

    // One pair of marks per bench, distinct bodies (a store of its own constant) so that
    // no two are merged.
    macro_rules! marks {
        ($($k:literal => $b:ident, $e:ident;)*) => {
            $(
                #[no_mangle]
                #[inline(never)]
                pub extern "C" fn $b() {
                    // SAFETY: single core, no interrupts; a plain store to a static.
                    unsafe { core::ptr::write_volatile(core::ptr::addr_of_mut!(MB_MARK), 2 * $k) };
                }
                #[no_mangle]
                #[inline(never)]
                pub extern "C" fn $e() {
                    // SAFETY: as above.
                    unsafe { core::ptr::write_volatile(core::ptr::addr_of_mut!(MB_MARK), 2 * $k + 1) };
                }
            )*
            const MARKS: &[(extern "C" fn(), extern "C" fn())] = &[$(($b, $e)),*];
        };
    }
    marks! {
        0 => mb_0_begin, mb_0_end; 1 => mb_1_begin, mb_1_end; 2 => mb_2_begin, mb_2_end;
        3 => mb_3_begin, mb_3_end; 4 => mb_4_begin, mb_4_end; 5 => mb_5_begin, mb_5_end;
        6 => mb_6_begin, mb_6_end; 7 => mb_7_begin, mb_7_end; 8 => mb_8_begin, mb_8_end;
        9 => mb_9_begin, mb_9_end; 10 => mb_10_begin, mb_10_end; 11 => mb_11_begin, mb_11_end;
        12 => mb_12_begin, mb_12_end; 13 => mb_13_begin, mb_13_end; 14 => mb_14_begin, mb_14_end;
        15 => mb_15_begin, mb_15_end; 16 => mb_16_begin, mb_16_end; 17 => mb_17_begin, mb_17_end;
        18 => mb_18_begin, mb_18_end;
    }

    #[entry]
    fn main() -> ! {
        assert_eq!(MARKS.len(), BENCHES.len());
        let mut sum = 0.0f32;
        for (b, (begin, end)) in BENCHES.iter().zip(MARKS.iter()) {
            let f = black_box(b.f);
            for i in 0..CALLS {
                let x = black_box(input(b, i));
                begin();
                let y = f(x);
                end();
                sum += black_box(y);
            }
        }
        hprintln!("mathbench: {} benches x {} calls, checksum {}", BENCHES.len(), CALLS, sum);
        debug::exit(debug::EXIT_SUCCESS);
        loop {}
    }

    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo) -> ! {
        debug::exit(debug::EXIT_FAILURE);
        loop {}
    }
}

/// One accuracy case: a call site's input range and the f64 reference.
#[cfg(not(target_os = "none"))]
struct Case {
    site: &'static str,
    func: &'static str,
    lo: f64,
    hi: f64,
    reference: fn(f64) -> f64,
    libm: fn(f32) -> f32,
    micromath: fn(f32) -> f32,
}

#[cfg(not(target_os = "none"))]
fn main() {
    // Two-argument functions over a one-parameter family: atan2 over the angle of a unit
    // circle point, hypot over legs (x, 0.7 x + 1).
    let cases = [
        Case { site: "Euler angles φ, θ (math, nav, model)", func: "sin", lo: -PI as f64, hi: PI as f64,
            reference: f64::sin, libm: libm::sinf, micromath: |x| F32Ext::sin(x) },
        Case { site: "Euler angles φ, θ (math, nav, model)", func: "cos", lo: -PI as f64, hi: PI as f64,
            reference: f64::cos, libm: libm::cosf, micromath: |x| F32Ext::cos(x) },
        Case { site: "ψ continuous (payload EKF, ±4π)", func: "sin", lo: -4.0 * PI as f64, hi: 4.0 * PI as f64,
            reference: f64::sin, libm: libm::sinf, micromath: |x| F32Ext::sin(x) },
        Case { site: "flight-path angle γ (wind, density)", func: "sin", lo: -FRAC_PI_2 as f64, hi: 0.0,
            reference: f64::sin, libm: libm::sinf, micromath: |x| F32Ext::sin(x) },
        Case { site: "low-pass factor e^(−2π f_c Δt)", func: "exp", lo: -2.0, hi: 0.0,
            reference: f64::exp, libm: libm::expf, micromath: |x| F32Ext::exp(x) },
        Case { site: "wind-profile logistic e^u (fit)", func: "exp", lo: -20.0, hi: 20.0,
            reference: f64::exp, libm: libm::expf, micromath: |x| F32Ext::exp(x) },
        Case { site: "density e^(−k h) (model, 0–40 km)", func: "exp", lo: -6.0, hi: 0.0,
            reference: f64::exp, libm: libm::expf, micromath: |x| F32Ext::exp(x) },
        Case { site: "σ = √variance (nav, wind)", func: "sqrt", lo: 1e-8, hi: 1e4,
            reference: f64::sqrt, libm: libm::sqrtf, micromath: |x| F32Ext::sqrt(x) },
        Case { site: "heading atan2 (model, wind fit)", func: "atan2", lo: -PI as f64, hi: PI as f64,
            reference: |a| {
                let a = a as f32;
                f64::from(libm::sinf(a)).atan2(f64::from(libm::cosf(a)))
            },
            libm: |a| libm::atan2f(libm::sinf(a), libm::cosf(a)),
            micromath: |a| F32Ext::atan2(libm::sinf(a), libm::cosf(a)) },
        Case { site: "crab asin, sideslip asin", func: "asin", lo: -0.95, hi: 0.95,
            reference: f64::asin, libm: libm::asinf, micromath: |x| F32Ext::asin(x) },
        Case { site: "intercept atan(y / L)", func: "atan", lo: -10.0, hi: 10.0,
            reference: f64::atan, libm: libm::atanf, micromath: |x| F32Ext::atan(x) },
        Case { site: "horizontal airspeed hypot", func: "hypot", lo: -50.0, hi: 50.0,
            reference: |x| x.hypot(0.7 * x + 1.0),
            libm: |x| libm::hypotf(x, 0.7 * x + 1.0), micromath: |x| F32Ext::hypot(x, 0.7 * x + 1.0) },
    ];
    const N: usize = 2_000_001;
    println!("| call site | fn | range | libm max abs | libm max rel | micromath max abs | micromath max rel |");
    println!("|---|---|---|---|---|---|---|");
    for c in &cases {
        let (mut la, mut lr, mut ma, mut mr) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for i in 0..N {
            let x = (c.lo + (c.hi - c.lo) * i as f64 / (N - 1) as f64) as f32;
            let r = (c.reference)(f64::from(x));
            let l = f64::from((c.libm)(x));
            let m = f64::from((c.micromath)(x));
            // An angle's error is wrapped to (−π, π] (atan2's ±π at the branch cut).
            let err = |v: f64| {
                let d = v - r;
                if c.func == "atan2" { (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI } else { d }
            };
            la = la.max(err(l).abs());
            ma = ma.max(err(m).abs());
            if r.abs() > 1e-3 {
                lr = lr.max((err(l) / r).abs());
                mr = mr.max((err(m) / r).abs());
            }
        }
        println!(
            "| {} | {} | [{:.3e}, {:.3e}] | {:.1e} | {:.1e} | {:.1e} | {:.1e} |",
            c.site, c.func, c.lo, c.hi, la, lr, ma, mr
        );
    }
    println!("(relative error where |reference| > 1e-3; {N} points per range; reference: f64 std)");
    // Instruction-count inputs come from the same sweep as on the M4 (printed for the record).
    println!("M4 benches: {} x {} calls", BENCHES.len(), CALLS);
}
