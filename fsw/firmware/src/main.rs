//! The flight software as Cortex-M4F firmware (QEMU `mps2-an386`), in lockstep with a
//! host over semihosting: processor-in-the-loop.
//!
//! Stream on the host's standard input (semihosting `SYS_READ` of `:tt`, blocking):
//!
//! ```text
//! config  = "FSWC" ++ u32_le(n) ++ postcard(FswConfig) [n bytes] ++ u32_le(crc32(postcard bytes))
//!         | "FSWP" ++ (the same) ++ u64_le(k)      fault injection: panic after k ticks
//! frames  = the plant -> fsw wire frames of the SIL, COBS(postcard ++ CRC-32) ++ 0x00 each
//! ```
//!
//! The `FSWP` form exists for the host's tests (sil/tests/pil.rs): it proves that a panic
//! of the firmware reaches the host as a clear error with the log kept.
//!
//! The configuration comes first, once; then the frames, in any chunking. They go through
//! the same `fsw::frame_loop::FrameLoop` as in the SIL: split, decode, push into the
//! `InputAssembler`, and at every `TickSync` step the fsw; the frames of
//! `FswOutputs::bus_messages()` go to standard output (`SYS_WRITE`), one write per tick,
//! followed by one more `0x00`: an empty frame, which no wire frame can be, ends the
//! tick's reply (the host, `sil/src/pil.rs`, reads up to it). A frame that does not split
//! or decode counts as rejected (`InputAssembler::reject_frame`).
//! End of the input: a line of statistics on standard error, exit status 0.
//!
//! A bad configuration, a panic or a fault: a message on standard error and exit status 1
//! (semihosting `SYS_EXIT` with a reason other than `ApplicationExit`; QEMU exits 1).
//!
//! No allocation; the fsw state and the buffers are statics (`.bss`), so the static RAM
//! of the image is the whole state and the stack is the working stack of one tick
//! (measured with cortex-m-rt's `paint-stack`, repainted after the start-up: the
//! high-water marks of the start-up and of the step loop are printed at exit).
#![no_std]
#![no_main]

use core::fmt::Write as _;
use core::mem::MaybeUninit;

use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hio, nr, syscall};
use crc::{Crc, CRC_32_ISO_HDLC};
use fsw::frame_loop::{FrameLoop, ReplySink};
use fsw::{Fsw, FswConfig, FswInputs};
use interfaces::wire::{self, MAX_FRAME_LEN};
use interfaces::BusMessage;

/// Magic of the configuration preamble.
const CONFIG_MAGIC: [u8; 4] = *b"FSWC";
/// Magic of the configuration preamble with a requested panic (fault injection).
const CONFIG_PANIC_MAGIC: [u8; 4] = *b"FSWP";
/// Largest postcard `FswConfig` accepted, in bytes.
const CONFIG_MAX_LEN: usize = 4096;
/// Bytes asked of the host per `SYS_READ`.
const RX_CHUNK: usize = 512;
/// Frames the fsw sends per tick, at most (`FswOutputs::bus_messages`).
const TX_FRAMES: usize = fsw::MAX_BUS_MESSAGES_PER_TICK;

const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// Semihosting file handles of the host's stdin / stdout.
#[derive(Clone, Copy)]
struct Host {
    stdin: usize,
    stdout: usize,
}

impl Host {
    fn open() -> Self {
        // `:tt` is the console: mode 0 ("r") the host's stdin, 4 ("w") its stdout.
        let open = |mode: usize| {
            // SAFETY: the name is NUL-terminated and outlives the call.
            let fd = unsafe { syscall!(OPEN, b":tt\0".as_ptr(), mode, 3) };
            if fd == usize::MAX {
                fatal(format_args!("cannot open the semihosting console (mode {mode})"));
            }
            fd
        };
        Self {
            stdin: open(nr::open::R),
            stdout: open(nr::open::W_TRUNC),
        }
    }

    /// Up to `buf.len()` bytes from stdin, blocking; 0 at the end of the input.
    fn read(self, buf: &mut [u8]) -> usize {
        // SAFETY: `buf` is valid for writes of `buf.len()` bytes.
        let unread = unsafe { syscall!(READ, self.stdin, buf.as_mut_ptr(), buf.len()) };
        if unread > buf.len() {
            fatal(format_args!("SYS_READ failed ({unread:#x})"));
        }
        buf.len() - unread
    }

    /// Exactly `buf.len()` bytes; `false` if the input ends first.
    fn read_exact(self, buf: &mut [u8]) -> bool {
        let mut at = 0;
        while at < buf.len() {
            let Some(rest) = buf.get_mut(at..) else { return false };
            let n = self.read(rest);
            if n == 0 {
                return false;
            }
            at += n;
        }
        true
    }

    /// All of `bytes` to stdout.
    fn write_all(self, mut bytes: &[u8]) {
        while !bytes.is_empty() {
            // SAFETY: `bytes` is valid for reads of `bytes.len()` bytes.
            let unwritten = unsafe { syscall!(WRITE, self.stdout, bytes.as_ptr(), bytes.len()) };
            if unwritten >= bytes.len() {
                fatal(format_args!("SYS_WRITE wrote nothing"));
            }
            bytes = bytes.get(bytes.len() - unwritten..).unwrap_or_default();
        }
    }
}

/// Print to the host's stderr (best effort).
fn eprint(args: core::fmt::Arguments<'_>) {
    if let Ok(mut err) = hio::hstderr() {
        let _ = err.write_fmt(args);
    }
}

/// Report on stderr and exit with status 1.
fn fatal(args: core::fmt::Arguments<'_>) -> ! {
    eprint(format_args!("fsw-firmware: error: {args}\n"));
    exit_failure()
}

fn exit_failure() -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}

/// Read and check the configuration preamble; with the `FSWP` magic also the tick count
/// after which to panic.
fn read_config(host: Host, buf: &mut [u8; CONFIG_MAX_LEN + 4]) -> (FswConfig, Option<u64>) {
    let mut head = [0u8; 8];
    if !host.read_exact(&mut head) {
        fatal(format_args!("the input ended before the configuration"));
    }
    let (magic, len) = head.split_at(4);
    let inject_panic = magic == CONFIG_PANIC_MAGIC;
    if magic != CONFIG_MAGIC && !inject_panic {
        fatal(format_args!(
            "the input does not start with the configuration magic \"FSWC\""
        ));
    }
    let len = u32::from_le_bytes([len[0], len[1], len[2], len[3]]) as usize;
    if len > CONFIG_MAX_LEN {
        fatal(format_args!("configuration of {len} bytes (at most {CONFIG_MAX_LEN})"));
    }
    let Some(area) = buf.get_mut(..len + 4) else {
        fatal(format_args!("configuration of {len} bytes"));
    };
    if !host.read_exact(area) {
        fatal(format_args!("the input ended inside the configuration"));
    }
    let (body, crc) = area.split_at(len);
    let received = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    let computed = CRC32.checksum(body);
    if received != computed {
        fatal(format_args!(
            "configuration CRC-32 mismatch: {received:#010x} sent, {computed:#010x} computed"
        ));
    }
    let config = match postcard::from_bytes::<FswConfig>(body) {
        Ok(config) => config,
        Err(e) => fatal(format_args!("the configuration does not decode: {e}")),
    };
    let panic_after = inject_panic.then(|| {
        let mut k = [0u8; 8];
        if !host.read_exact(&mut k) {
            fatal(format_args!("the input ended inside the fault-injection tick count"));
        }
        u64::from_le_bytes(k)
    });
    (config, panic_after)
}

/// Paint the free stack below the caller again (after the start-up, whose temporaries
/// such as the configuration and the `Fsw` value are larger than a tick's frame), so
/// that [`stack_peak_bytes`] then measures the step loop alone.
#[inline(never)]
fn repaint_free_stack() {
    extern "C" {
        static _stack_end: u32;
    }
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    // Everything below this function's stack pointer is free (no interrupt is enabled);
    // keep a margin for this function's own spills.
    let sp = cortex_m::register::msp::read() as usize & !3;
    let mut p = bottom;
    while p + 64 < sp {
        // SAFETY: [bottom, sp - 64) is unused stack, word aligned, mapped RAM.
        unsafe { core::ptr::write_volatile(p as *mut u32, cortex_m_rt::STACK_PAINT_VALUE) };
        p += 4;
    }
}

/// Marks for counting instructions per tick (tools/qemu-insn-per-tick.c, a QEMU TCG
/// plugin given the addresses of these symbols): the fsw step runs between the two.
/// Distinct bodies so that the linker does not fold them into one.
#[no_mangle]
#[inline(never)]
pub extern "C" fn pil_step_begin() {
    // SAFETY: no-op.
    unsafe { core::arch::asm!("nop", options(nomem, nostack, preserves_flags)) };
}

/// See [`pil_step_begin`].
#[no_mangle]
#[inline(never)]
pub extern "C" fn pil_step_end() {
    // SAFETY: no-op.
    unsafe { core::arch::asm!("nop", "nop", options(nomem, nostack, preserves_flags)) };
}

/// Stack high-water mark in bytes: the painted words (cortex-m-rt `paint-stack`) from
/// the bottom of the stack that are still intact.
fn stack_peak_bytes() -> usize {
    extern "C" {
        static _stack_start: u32;
        static _stack_end: u32;
    }
    const PAINT: u32 = cortex_m_rt::STACK_PAINT_VALUE;
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    let mut p = bottom;
    while p < top {
        // SAFETY: [bottom, top) is the stack region, word aligned, mapped RAM.
        if unsafe { core::ptr::read_volatile(p as *const u32) } != PAINT {
            break;
        }
        p += 4;
    }
    top - p
}

/// The fsw state and the link buffers, all statics.
struct State {
    fsw: &'static mut Fsw,
    frames: &'static mut FrameLoop,
    rx: &'static mut [u8; RX_CHUNK],
    tx: &'static mut [u8; TX_LEN],
    /// Fault injection: panic once this many ticks have been stepped.
    panic_after: Option<u64>,
}

/// The reply buffer: the frames of one tick and the end-of-reply `0x00`.
const TX_LEN: usize = TX_FRAMES * MAX_FRAME_LEN + 1;

/// Read the configuration, build the fsw and put it with the buffers in statics.
#[inline(never)]
fn start_up(host: Host) -> State {
    let config_buf = cortex_m::singleton!(: [u8; CONFIG_MAX_LEN + 4] = [0; CONFIG_MAX_LEN + 4]);
    let Some(config_buf) = config_buf else {
        fatal(format_args!("singleton"))
    };
    let (config, panic_after) = read_config(host, config_buf);
    let valid = match config.validated() {
        Ok(valid) => valid,
        Err(e) => fatal(format_args!("invalid configuration: {e}")),
    };
    // The fsw state (≈ 11 kB) is written straight into its static: built on the stack
    // and moved there, it would hold the start-up stack at ≈ 23 kB.
    let Some(fsw_slot) = cortex_m::singleton!(: MaybeUninit<Fsw> = MaybeUninit::uninit()) else {
        fatal(format_args!("singleton"))
    };
    let fsw = fsw_slot.write(Fsw::from_valid(valid));
    drop(config);
    let Some(frames) = cortex_m::singleton!(: FrameLoop = FrameLoop::new()) else {
        fatal(format_args!("singleton"))
    };
    let bufs = cortex_m::singleton!(: ([u8; RX_CHUNK], [u8; TX_LEN]) =
        ([0; RX_CHUNK], [0; TX_LEN]));
    let Some((rx, tx)) = bufs else {
        fatal(format_args!("singleton"))
    };
    State {
        fsw,
        frames,
        rx,
        tx,
        panic_after,
    }
}

/// Ticks stepped and frames rejected, at the end of the input.
struct RunEnd {
    ticks: u64,
    rejected: u64,
}

/// Where a tick's reply goes: its frames encoded into the transmit buffer, written to the
/// host at the end of the reply with the end-of-reply `0x00`; the step between the
/// markers the instruction counter looks for (`pil_step_begin` / `pil_step_end`).
struct HostReply<'a> {
    host: Host,
    tx: &'a mut [u8; TX_LEN],
    len: usize,
    panic_after: Option<u64>,
}

impl ReplySink for HostReply<'_> {
    /// Every error here is fatal (`fatal` does not return): nothing to hand back.
    type Error = core::convert::Infallible;

    fn before_step(&mut self, _inputs: &FswInputs, ticks_before: u64) {
        if self.panic_after == Some(ticks_before) {
            panic!("fault injection: the host asked for a panic after {ticks_before} ticks");
        }
        pil_step_begin();
    }

    fn after_step(&mut self) {
        pil_step_end();
    }

    fn message(&mut self, msg: &BusMessage) -> Result<(), Self::Error> {
        let Some(dst) = self.tx.get_mut(self.len..) else {
            fatal(format_args!("tx buffer"))
        };
        match wire::encode(msg, dst) {
            Ok(f) => self.len += f.len(),
            Err(e) => fatal(format_args!("cannot encode a reply: {e}")),
        }
        Ok(())
    }

    fn end_of_reply(&mut self) -> Result<(), Self::Error> {
        // End of the tick's reply: an empty frame.
        let Some(end) = self.tx.get_mut(self.len) else {
            fatal(format_args!("tx buffer"))
        };
        *end = 0;
        self.host.write_all(self.tx.get(..self.len + 1).unwrap_or_default());
        self.len = 0;
        Ok(())
    }
}

/// The lockstep loop, the SIL's own ([`fsw::frame_loop::FrameLoop`]): until the end of the input.
#[inline(never)]
fn run(host: Host, s: State) -> RunEnd {
    let State {
        fsw,
        frames,
        rx,
        tx,
        panic_after,
    } = s;
    let mut reply = HostReply {
        host,
        tx,
        len: 0,
        panic_after,
    };
    loop {
        let n = host.read(rx);
        if n == 0 {
            return RunEnd {
                ticks: frames.ticks(),
                rejected: frames.frames_rejected(),
            };
        }
        let Ok(()) = frames.push_bytes(fsw, rx.get(..n).unwrap_or_default(), &mut reply);
    }
}

#[entry]
fn main() -> ! {
    let host = Host::open();
    let state = start_up(host);
    let startup_stack = stack_peak_bytes();
    repaint_free_stack();
    let end = run(host, state);
    eprint(format_args!(
        "fsw-firmware: end of input: {} ticks, {} frames rejected, peak stack {} bytes \
         in the step loop, {startup_stack} bytes at start-up\n",
        end.ticks,
        end.rejected,
        stack_peak_bytes()
    ));
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::bkpt();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    cortex_m::interrupt::disable();
    eprint(format_args!("fsw-firmware: panic: {info}\n"));
    exit_failure()
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    eprint(format_args!("fsw-firmware: hard fault: {frame:?}\n"));
    exit_failure()
}

#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    fatal(format_args!("unexpected exception or interrupt {irqn}"));
}
