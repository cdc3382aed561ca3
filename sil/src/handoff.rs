//! The lockstep hand-off between the plant and fsw threads of a threaded run
//! ([`crate::run`]): a one-frame channel whose receiver spins, then yields, then parks.

use std::sync::{Arc, OnceLock};
use std::thread;
use std::time::Instant;

use crossbeam_channel::{bounded, Receiver, Sender};

/// One direction of the lockstep: a crossbeam channel of frames, and the receiving
/// thread's handle so that the sender can wake it.
///
/// In lockstep the other side usually answers within microseconds, and parking a thread
/// every tick costs more than the tick's work. So the receiver first spins on the channel
/// (the budget halves when it misses, and is probed again at its maximum every
/// [`SPIN_PROBE_RECEIVES`] receives), then polls yielding the core, so that our recorder
/// thread can run, and finally parks until the sender's unpark. A yield can also hand the
/// core to another program's thread for a whole scheduler slice: polling that way made
/// 100 s of `blast_of_wind` take 15–83 s beside a campaign, and minutes beside a `nice`
/// one. So when a wait sees two long yields (the recorder takes one at most), the
/// receiver stops yielding for [`UNYIELDING_RECEIVES`] receives (measured beside a
/// 2-job campaign: 300 s in 0.4–0.9 s). Spinning, yielding and parking only change *when*
/// a frame is taken, never *which*: the run stays deterministic (the clock read here
/// decides nothing else).
pub(crate) fn lockstep_channel() -> (LockstepSender, LockstepReceiver) {
    let (tx, rx) = bounded::<Vec<u8>>(1);
    let wake = Arc::new(OnceLock::new());
    (
        LockstepSender {
            tx: Some(tx),
            wake: Arc::clone(&wake),
        },
        LockstepReceiver {
            rx,
            wake,
            spin_budget: SPIN_MAX,
            receives: 0,
            unyielding_receives: 0,
        },
    )
}

/// The sending end of [`lockstep_channel`].
pub(crate) struct LockstepSender {
    /// `None` only while dropping.
    tx: Option<Sender<Vec<u8>>>,
    wake: Arc<OnceLock<thread::Thread>>,
}

impl LockstepSender {
    /// Send a frame and wake the receiver (cheap when it is not parked).
    pub(crate) fn send(&self, bytes: Vec<u8>) -> Result<(), ()> {
        let tx = self.tx.as_ref().ok_or(())?;
        tx.send(bytes).map_err(|_| ())?;
        if let Some(t) = self.wake.get() {
            t.unpark();
        }
        Ok(())
    }
}

impl Drop for LockstepSender {
    /// Disconnect first, then wake the receiver, so that it sees the disconnection.
    fn drop(&mut self) {
        drop(self.tx.take());
        if let Some(t) = self.wake.get() {
            t.unpark();
        }
    }
}

/// The receiving end of [`lockstep_channel`].
pub(crate) struct LockstepReceiver {
    rx: Receiver<Vec<u8>>,
    wake: Arc<OnceLock<thread::Thread>>,
    spin_budget: u32,
    receives: u32,
    /// Receives left that do not yield, since a yield ran another program's thread.
    unyielding_receives: u32,
}

impl LockstepReceiver {
    /// The next frame; `Err` once the sender is gone and the channel empty.
    pub(crate) fn recv(&mut self) -> Result<Vec<u8>, crossbeam_channel::RecvError> {
        // Registered before the first look at the channel: a frame sent before this is
        // seen by the look, one sent after it comes with an unpark.
        self.wake.get_or_init(thread::current);
        self.receives = self.receives.wrapping_add(1);
        if self.receives.is_multiple_of(SPIN_PROBE_RECEIVES) {
            self.spin_budget = SPIN_MAX;
        }
        self.unyielding_receives = self.unyielding_receives.saturating_sub(1);
        let mut spins = 0;
        let mut yields = 0;
        let mut long_yields = 0;
        loop {
            match self.rx.try_recv() {
                Ok(v) => return Ok(v),
                Err(crossbeam_channel::TryRecvError::Disconnected) => return Err(crossbeam_channel::RecvError),
                Err(crossbeam_channel::TryRecvError::Empty) => {}
            }
            if spins < self.spin_budget {
                spins += 1;
                std::hint::spin_loop();
                continue;
            }
            if spins == self.spin_budget {
                // Missed: spin less next time.
                self.spin_budget = (self.spin_budget / 2).max(SPIN_MIN);
                spins += 1;
            }
            if self.unyielding_receives == 0 && yields < YIELD_MAX {
                // Let our own recorder thread run while we wait, unless that hands the
                // core to another program's thread for a whole slice.
                yields += 1;
                let before = Instant::now();
                thread::yield_now();
                if before.elapsed() > YIELD_CONTENDED {
                    // Our recorder writes a batch in one go and then sleeps, so a second
                    // long yield while waiting for the same frame was another program's.
                    long_yields += 1;
                    if long_yields >= 2 {
                        self.unyielding_receives = UNYIELDING_RECEIVES;
                    }
                }
                continue;
            }
            thread::park();
        }
    }
}

/// Largest spin budget of [`LockstepReceiver`] (polls, ≈ 10–20 ns each): it must cover a
/// plant tick with its recording, for the fsw side.
const SPIN_MAX: u32 = 1_000;
/// Yields while waiting for one frame before parking (measured: 2 000 gave the fastest
/// lockstep with the recorder on two cores).
const YIELD_MAX: u32 = 2_000;
/// A yield that took longer than this ran another program's thread.
const YIELD_CONTENDED: std::time::Duration = std::time::Duration::from_micros(500);
/// Receives without yields after a contended yield (100 s of flight at the 100 Hz tick).
const UNYIELDING_RECEIVES: u32 = 10_000;
/// Smallest spin budget of [`LockstepReceiver`].
const SPIN_MIN: u32 = 16;
/// Receives between two probes of the full spin budget.
const SPIN_PROBE_RECEIVES: u32 = 256;
