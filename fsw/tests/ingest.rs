//! The input assembler: what it takes, what it rejects and counts (invalid, non-finite,
//! repeated or out-of-order samples, undecodable frames), and the frame loop around it.

use fsw::frame_loop::{FrameLoop, ReplySink};
use fsw::{Fsw, FswConfig, InputAssembler};
use interfaces::wire::{self, MAX_FRAME_LEN};
use interfaces::{BusMessage, GyroSample, Header, NavFix, TickSync};

fn gyro(time_us: u64, w: f32) -> BusMessage {
    BusMessage::Gyro(GyroSample {
        header: Header { seq: 0, time_us },
        omega_payload_body_radps: [w, 0.0, 0.0],
        valid: true,
    })
}

fn fix(time_us: u64) -> BusMessage {
    BusMessage::NavFix(NavFix {
        header: Header { seq: 0, time_us },
        valid: true,
        ..NavFix::default()
    })
}

fn tick(time_us: u64, k: u64) -> BusMessage {
    BusMessage::Tick(TickSync {
        header: Header { seq: 0, time_us },
        tick: k,
    })
}

#[test]
fn a_sample_older_than_or_as_old_as_the_last_of_its_stream_is_rejected() {
    let mut a = InputAssembler::new();
    assert!(a.push(&gyro(10_000, 0.1)).is_none());
    // Repeated (same time of validity) and older: rejected, the newer one kept.
    assert!(a.push(&gyro(10_000, 0.2)).is_none());
    assert!(a.push(&gyro(5_000, 0.3)).is_none());
    // Another stream keeps its own clock: a fix at 5 ms is its first, taken.
    assert!(a.push(&fix(5_000)).is_none());
    let inputs = a.push(&tick(10_000, 1)).expect("tick closes the inputs");
    assert_eq!(inputs.gyro.map(|g| g.omega_payload_body_radps[0]), Some(0.1));
    assert!(inputs.nav_fix.is_some());
    assert_eq!(inputs.counters.rejected, 2);
    assert_eq!(inputs.counters.accepted, 3); // gyro, fix, tick
                                             // Order is by stream, over ticks: a sample older than the last tick's is refused too.
    assert!(a.push(&gyro(9_000, 0.4)).is_none());
    assert!(a.push(&gyro(15_000, 0.5)).is_none());
    let inputs = a.push(&tick(20_000, 2)).expect("tick");
    assert_eq!(inputs.gyro.map(|g| g.omega_payload_body_radps[0]), Some(0.5));
    assert_eq!(inputs.counters.rejected, 3);
}

#[test]
fn invalid_and_non_finite_samples_are_rejected_without_moving_the_stream_clock() {
    let mut a = InputAssembler::new();
    let BusMessage::Gyro(mut g) = gyro(20_000, 0.1) else {
        unreachable!()
    };
    g.valid = false;
    assert!(a.push(&BusMessage::Gyro(g)).is_none());
    assert!(a.push(&gyro(20_000, f32::NAN)).is_none());
    // Neither was taken, so a finite sample of the same time still is.
    assert!(a.push(&gyro(20_000, 0.3)).is_none());
    let inputs = a.push(&tick(20_000, 2)).expect("tick");
    assert_eq!(inputs.gyro.map(|g| g.omega_payload_body_radps[0]), Some(0.3));
    assert_eq!(inputs.counters.rejected, 2);
}

/// Collects the reply of each tick.
#[derive(Default)]
struct Collect {
    messages: Vec<BusMessage>,
    replies: usize,
    steps: Vec<u64>,
}

impl ReplySink for Collect {
    type Error = ();
    fn before_step(&mut self, _inputs: &fsw::FswInputs, ticks_before: u64) {
        self.steps.push(ticks_before);
    }
    fn message(&mut self, msg: &BusMessage) -> Result<(), ()> {
        self.messages.push(*msg);
        Ok(())
    }
    fn end_of_reply(&mut self) -> Result<(), ()> {
        self.replies += 1;
        Ok(())
    }
}

fn frames(msgs: &[BusMessage]) -> Vec<u8> {
    let mut out = Vec::new();
    for m in msgs {
        let mut buf = [0u8; MAX_FRAME_LEN];
        out.extend_from_slice(wire::encode(m, &mut buf).expect("encodes"));
    }
    out
}

#[test]
fn the_frame_loop_steps_once_per_tick_whatever_the_chunking_and_counts_bad_frames() {
    let config = FswConfig::default();
    let stream = {
        let mut s = frames(&[gyro(0, 0.0), fix(0), tick(0, 0)]);
        s.extend_from_slice(&[0x07, 0x13, 0x00]); // a damaged frame
        s.extend(frames(&[gyro(10_000, 0.0), tick(10_000, 1)]));
        s
    };
    let mut replies = Vec::new();
    for chunk in [1usize, 7, stream.len()] {
        let mut fsw = Fsw::new(&config).expect("default config");
        let mut lp = FrameLoop::new();
        let mut sink = Collect::default();
        for part in stream.chunks(chunk) {
            lp.push_bytes(&mut fsw, part, &mut sink).expect("collects");
        }
        assert_eq!(lp.ticks(), 2, "chunk {chunk}");
        assert_eq!(lp.frames_rejected(), 1, "chunk {chunk}");
        assert_eq!(sink.steps, vec![0, 1]);
        assert_eq!(sink.replies, 2);
        // The damaged frame is in the second tick's telemetry count.
        let rejected: Vec<u32> = sink
            .messages
            .iter()
            .filter_map(|m| match m {
                BusMessage::Telemetry(t) => Some(t.messages_rejected),
                _ => None,
            })
            .collect();
        assert_eq!(rejected, vec![0, 1], "chunk {chunk}");
        replies.push(sink.messages);
    }
    // Byte-by-byte, in 7-byte chunks or whole: the same replies (compared as frames:
    // NaN fields are not equal to themselves).
    let replies: Vec<Vec<u8>> = replies.iter().map(|r| frames(r)).collect();
    assert!(replies.windows(2).all(|w| w[0] == w[1]));
    // Without the wire (`push_message`): the same replies too, the damaged frame aside.
    let mut fsw = Fsw::new(&config).expect("default config");
    let mut lp = FrameLoop::new();
    let mut sink = Collect::default();
    for m in [gyro(0, 0.0), fix(0), tick(0, 0), gyro(10_000, 0.0), tick(10_000, 1)] {
        lp.push_message(&mut fsw, &m, &mut sink).expect("collects");
    }
    let direct = frames(&sink.messages);
    let first_tick = frames(&sink.messages[..5]).len();
    assert_eq!(direct.len(), replies[0].len());
    assert_eq!(direct[..first_tick], replies[0][..first_tick]);
}

fn observation(time_us: u64, u_px: f32) -> interfaces::TargetObservation {
    let mut o = interfaces::TargetObservation {
        header: Header { seq: 0, time_us },
        in_view: true,
        detection_count: 1,
        quality: 0.9,
        pixel_sigma_px: 1.0,
        valid: true,
        ..interfaces::TargetObservation::default()
    };
    o.detections[0] = interfaces::LandmarkDetection {
        landmark: 0,
        u_px,
        v_px: 500.0,
        valid: true,
    };
    o
}

type Step = (Option<interfaces::TargetObservation>, fsw::ingest::IngestCounters, u32);

fn step_with(a: &mut InputAssembler, fsw: &mut Fsw, msgs: &[interfaces::TargetObservation], now_us: u64) -> Step {
    for m in msgs {
        assert!(a.push(&BusMessage::TargetObservation(*m)).is_none());
    }
    let inputs = a.push(&tick(now_us, now_us / 10_000)).expect("tick");
    fsw.step(&inputs);
    (inputs.target_observation, inputs.counters, fsw.target_observations())
}

/// Target observations, stamped with their capture time: a sound one is taken at the tick
/// it arrives in, up to 10 s old; one from the future, too old, repeated, or malformed is
/// rejected and counted, never reaches the inputs; the fsw keeps the latest and counts them.
#[test]
fn target_observations_are_checked_kept_and_counted() {
    use interfaces::TargetObservation;
    let mut a = InputAssembler::new();
    let mut fsw = Fsw::new(&FswConfig::default()).expect("fsw");
    // Captured 0.2 s before the tick: taken.
    let (o, c, n) = step_with(&mut a, &mut fsw, &[observation(300_000, 512.0)], 500_000);
    assert_eq!(o.map(|o| o.detections[0].u_px), Some(512.0));
    assert_eq!((c.accepted, c.rejected, n), (2, 0, 1));
    // Not in view is a sound observation too.
    let not_in_view = TargetObservation {
        header: Header {
            seq: 1,
            time_us: 800_000,
        },
        pixel_sigma_px: 1.0,
        valid: true,
        ..TargetObservation::default()
    };
    let (o, c, n) = step_with(&mut a, &mut fsw, &[not_in_view], 1_000_000);
    assert!(o.is_some_and(|o| !o.in_view));
    assert_eq!((c.accepted, c.rejected, n), (4, 0, 2));
    // Malformed, each rejected at once; the latest sound one stays the fsw's.
    let good = observation(1_300_000, 100.0);
    let mut bad = Vec::new();
    let breaks: [fn(&mut TargetObservation); 10] = [
        |o| o.valid = false,
        |o| o.in_view = false,
        |o| o.detection_count = 5,
        |o| o.detection_count = 2,
        |o| o.detections[0].u_px = f32::NAN,
        |o| o.detections[0].v_px = -1.0,
        |o| o.detections[0].landmark = 4,
        |o| o.detections[1].valid = true,
        |o| o.quality = 1.5,
        |o| o.pixel_sigma_px = f32::INFINITY,
    ];
    for f in breaks {
        let mut o = good;
        f(&mut o);
        assert!(!fsw::ingest::target_observation_is_sound(&o), "{o:?}");
        bad.push(o);
    }
    // Two detections of the same landmark.
    let mut twice = good;
    twice.detection_count = 2;
    twice.detections[1] = twice.detections[0];
    bad.push(twice);
    assert!(fsw::ingest::target_observation_is_sound(&good));
    let (o, c, n) = step_with(&mut a, &mut fsw, &bad, 1_500_000);
    assert!(o.is_none());
    assert_eq!((c.accepted, c.rejected, n), (5, 11, 2));
    assert_eq!(fsw.target_observation().map(|o| o.header.time_us), Some(800_000));
    // From the future, or more than 10 s old: rejected at the tick.
    let (o, c, _) = step_with(&mut a, &mut fsw, &[observation(2_100_000, 1.0)], 2_000_000);
    assert!(o.is_none() && c.rejected == 12, "{c:?}");
    let (o, c, _) = step_with(&mut a, &mut fsw, &[observation(1_900_000, 1.0)], 11_910_000);
    assert!(o.is_none() && c.rejected == 13, "{c:?}");
    // Exactly 10 s old: taken; the same capture time again: rejected.
    let (o, _, n) = step_with(&mut a, &mut fsw, &[observation(1_920_000, 2.0)], 11_920_000);
    assert!(o.is_some() && n == 3);
    let (o, c, _) = step_with(&mut a, &mut fsw, &[observation(1_920_000, 3.0)], 11_930_000);
    assert!(o.is_none() && c.rejected == 14, "{c:?}");
    // Two in one tick: the newer is taken (the older counts as taken); an older third is
    // rejected.
    let three = [
        observation(12_100_000, 4.0),
        observation(12_200_000, 5.0),
        observation(12_150_000, 6.0),
    ];
    let (o, c, n) = step_with(&mut a, &mut fsw, &three, 12_300_000);
    assert_eq!(o.map(|o| o.detections[0].u_px), Some(5.0));
    assert_eq!((c.rejected, n), (15, 4));
    assert_eq!(fsw.target_observation().map(|o| o.detections[0].u_px), Some(5.0));
    fsw.reset();
    assert!(fsw.target_observation().is_none() && fsw.target_observations() == 0);
}
