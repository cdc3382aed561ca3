//! Processor in the loop: the fsw firmware (`fsw/firmware`, built by `make fsw-firmware`)
//! running under QEMU (`mps2-an386`, Cortex-M4F) in place of the in-process fsw.
//!
//! The link is the firmware's standard input and output over semihosting (see
//! `fsw/firmware/src/main.rs`): first the configuration preamble
//! `"FSWC" ++ u32_le(n) ++ postcard(FswConfig) ++ u32_le(CRC-32)`, then, each tick, the
//! plant's wire frames of the tick (exactly the bytes the in-process fsw gets) and back
//! the fsw's frames followed by one extra `0x00`: an empty frame, which no wire frame can
//! be, marks the end of the tick's reply. A blocking `SYS_READ` in the firmware makes the
//! exchange a lockstep, so the frames are those of the SIL run.
//!
//! QEMU runs in a process group of its own (a Ctrl-C on the terminal reaches `sil`,
//! which ends the flight and finishes the log, not QEMU), and stops whatever happens to
//! `sil`: on a normal end its input closes (the firmware exits 0 at the end of its
//! input); on an error or a panic [`PilLink`]'s drop kills it; if `sil` itself is killed,
//! the kernel kills QEMU (`PR_SET_PDEATHSIG`; QEMU blocked in a semihosting read does not
//! notice its input closing).

use std::io::{Read, Write};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use fsw::FswConfig;
use interfaces::rates::FSW_DT_S;

/// Where `make fsw-firmware` puts the firmware, relative to the workspace root.
pub const DEFAULT_FIRMWARE: &str = "target/firmware/thumbv7em-none-eabihf/release/fsw-firmware";

/// The QEMU binary used unless told otherwise.
pub const DEFAULT_QEMU: &str = "qemu-system-arm";

/// How long to wait for the firmware's reply to one tick before declaring it hung. A tick
/// takes microseconds to milliseconds under QEMU; the wait only bounds a hang and never
/// changes what is computed.
pub const REPLY_TIMEOUT: Duration = Duration::from_secs(30);

/// How to run the firmware.
#[derive(Debug, Clone)]
pub struct PilOptions {
    /// The firmware ELF.
    pub firmware: PathBuf,
    /// The QEMU system emulator for Arm.
    pub qemu: PathBuf,
    /// Extra arguments for QEMU (e.g. `-plugin ...` to count instructions).
    pub qemu_args: Vec<String>,
    /// Fault injection, for tests of the host's handling: the firmware panics after this
    /// many ticks (preamble magic `FSWP`, see `fsw/firmware/src/main.rs`).
    pub inject_panic_after_ticks: Option<u64>,
}

impl Default for PilOptions {
    fn default() -> Self {
        Self {
            firmware: PathBuf::from(DEFAULT_FIRMWARE),
            qemu: PathBuf::from(DEFAULT_QEMU),
            qemu_args: Vec::new(),
            inject_panic_after_ticks: None,
        }
    }
}

/// Why the processor-in-the-loop link failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum PilError {
    /// The firmware file is not there.
    FirmwareMissing {
        /// The path given.
        path: PathBuf,
        /// Why it cannot be read.
        reason: String,
    },
    /// The firmware file is not a 32-bit ARM ELF executable.
    FirmwareNotArmElf {
        /// The path given.
        path: PathBuf,
    },
    /// QEMU could not be started.
    QemuMissing {
        /// The binary tried.
        qemu: PathBuf,
        /// Why.
        reason: String,
    },
    /// The firmware stopped (exited, crashed, panicked) before the run ended.
    FirmwareStopped {
        /// \[s\] time of the tick being exchanged.
        time_s: f64,
        /// QEMU's exit status, when it has exited.
        status: Option<ExitStatus>,
        /// What the firmware and QEMU wrote on standard error.
        stderr: String,
    },
    /// The firmware did not answer a tick in time.
    Timeout {
        /// \[s\] time of the tick.
        time_s: f64,
        /// How long it was given.
        waited: Duration,
    },
    /// The fsw configuration cannot be sent to the firmware (it does not encode, or is
    /// larger than the firmware's buffer).
    ConfigNotSendable {
        /// Why.
        reason: String,
    },
    /// The firmware exited with a failure at the end of the run.
    BadExit {
        /// QEMU's exit status.
        status: ExitStatus,
        /// Standard error.
        stderr: String,
    },
}

impl core::fmt::Display for PilError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let stderr_text = |s: &str| {
            if s.trim().is_empty() {
                "(nothing on its standard error)".to_owned()
            } else {
                format!("its standard error:\n{}", s.trim_end())
            }
        };
        match self {
            PilError::FirmwareMissing { path, reason } => write!(
                f,
                "the PIL firmware {} cannot be read ({reason})\n  = help: build it with `make fsw-firmware`, or give its path with --firmware",
                path.display()
            ),
            PilError::FirmwareNotArmElf { path } => write!(
                f,
                "the PIL firmware {} is not a 32-bit ARM ELF executable\n  = help: build it with `make fsw-firmware` (target/firmware/thumbv7em-none-eabihf/release/fsw-firmware), or give its path with --firmware",
                path.display()
            ),
            PilError::QemuMissing { qemu, reason } => write!(
                f,
                "cannot start QEMU `{}` ({reason})\n  = help: install it (Debian: apt-get install qemu-system-arm) or give its path with --qemu",
                qemu.display()
            ),
            PilError::FirmwareStopped { time_s, status, stderr } => {
                let how = status.map_or_else(|| "stopped answering".to_owned(), |s| format!("exited ({s})"));
                write!(
                    f,
                    "the PIL firmware {how} at t = {time_s:.3} s; {}",
                    stderr_text(stderr)
                )
            }
            PilError::Timeout { time_s, waited } => write!(
                f,
                "the PIL firmware did not answer the tick at t = {time_s:.3} s within {} s (hung?); QEMU was stopped",
                waited.as_secs()
            ),
            PilError::ConfigNotSendable { reason } => write!(
                f,
                "the fsw configuration cannot be sent to the PIL firmware: {reason}\n  = help: fly it in SIL (without --pil), or shorten the configuration (e.g. fewer heading-profile steps or wind-prediction update times)"
            ),
            PilError::BadExit { status, stderr } => write!(
                f,
                "the PIL firmware ended with a failure ({status}); {}",
                stderr_text(stderr)
            ),
        }
    }
}

impl std::error::Error for PilError {}

/// What the firmware reported at the end of a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PilEnd {
    /// The firmware's last line on standard error (ticks, rejected frames, peak stack).
    pub report: String,
}

/// Identity of the firmware and emulator of a run, for the log's `pil` metadata.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PilIdentity {
    /// The firmware path as given.
    pub firmware: String,
    /// \[bytes\] size of the ELF.
    pub firmware_bytes: u64,
    /// CRC-32 of the ELF, hexadecimal.
    pub firmware_crc32: String,
    /// QEMU's `--version` first line.
    pub qemu_version: String,
    /// The QEMU command line.
    pub qemu_command: String,
}

impl PilIdentity {
    /// As a metadata map.
    #[must_use]
    pub fn to_map(&self) -> std::collections::BTreeMap<String, String> {
        [
            ("firmware", &self.firmware),
            ("firmware_bytes", &self.firmware_bytes.to_string()),
            ("firmware_crc32", &self.firmware_crc32),
            ("qemu_version", &self.qemu_version),
            ("qemu_command", &self.qemu_command),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v.clone()))
        .collect()
    }
}

/// QEMU as a child process; killed and reaped when dropped unless it has exited.
struct Qemu {
    child: Child,
}

impl Qemu {
    /// Its exit status once it has exited, waiting at most `limit`; `None` if it still runs.
    fn exit_within(&mut self, limit: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + limit;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) => return Some(s),
                Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(5)),
                _ => return None,
            }
        }
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

/// The host end of the link to the firmware under QEMU.
pub struct PilLink {
    qemu: Qemu,
    stdin: Option<ChildStdin>,
    replies: Receiver<Vec<u8>>,
    stderr: Option<JoinHandle<String>>,
    /// Exchanges done (fsw ticks and attitude sub-ticks).
    ticks: u64,
    /// \[s\] time between two exchanges (the fsw tick, or the attitude sub-tick).
    exchange_period_s: f64,
    identity: PilIdentity,
}

impl core::fmt::Debug for PilLink {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PilLink")
            .field("identity", &self.identity)
            .field("ticks", &self.ticks)
            .finish_non_exhaustive()
    }
}

/// \[bytes\] largest configuration the firmware takes (`CONFIG_MAX_LEN` of fsw/firmware).
pub const FIRMWARE_CONFIG_MAX_LEN: usize = 4096;

/// The configuration preamble the firmware reads first (with a fault injection: the
/// tick count after which it panics); an error when the configuration does not encode or
/// does not fit the firmware's buffer.
pub fn config_preamble(config: &FswConfig, panic_after_ticks: Option<u64>) -> Result<Vec<u8>, PilError> {
    let body = postcard::to_allocvec(config).map_err(|e| PilError::ConfigNotSendable {
        reason: format!("postcard: {e}"),
    })?;
    if body.len() > FIRMWARE_CONFIG_MAX_LEN {
        return Err(PilError::ConfigNotSendable {
            reason: format!(
                "{} bytes, the firmware takes at most {FIRMWARE_CONFIG_MAX_LEN}",
                body.len()
            ),
        });
    }
    let mut out = if panic_after_ticks.is_some() {
        b"FSWP".to_vec()
    } else {
        b"FSWC".to_vec()
    };
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
    if let Some(k) = panic_after_ticks {
        out.extend_from_slice(&k.to_le_bytes());
    }
    Ok(out)
}

/// QEMU's arguments for `firmware` (before `options.qemu_args`).
fn qemu_base_args(firmware: &Path) -> Vec<String> {
    [
        "-machine",
        "mps2-an386",
        "-cpu",
        "cortex-m4",
        "-display",
        "none",
        "-monitor",
        "none",
        "-serial",
        "none",
        "-semihosting-config",
        "enable=on,target=native",
        "-kernel",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .chain([firmware.display().to_string()])
    .collect()
}

fn qemu_version(qemu: &Path) -> Result<String, PilError> {
    let out = Command::new(qemu)
        .arg("--version")
        .stdin(Stdio::null())
        .output()
        .map_err(|e| PilError::QemuMissing {
            qemu: qemu.to_owned(),
            reason: e.to_string(),
        })?;
    Ok(String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .unwrap_or("unknown")
        .to_owned())
}

/// Linux: the child gets SIGKILL when the thread that started it dies (`sil` killed, or
/// crashed): QEMU blocked in a semihosting read does not notice its input closing.
#[cfg(target_os = "linux")]
fn die_with_parent(command: &mut Command) {
    // SAFETY: only async-signal-safe calls (prctl, getppid, _exit) between fork and exec.
    let parent = unsafe { libc::getpid() };
    unsafe {
        command.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The parent died before the prctl: nobody would reap us.
            if libc::getppid() != parent {
                libc::_exit(1);
            }
            Ok(())
        });
    }
}

/// Elsewhere: [`PilLink`]'s drop kills QEMU; a killed `sil` may leave it running.
#[cfg(not(target_os = "linux"))]
fn die_with_parent(_command: &mut Command) {}

/// Split the firmware's output into tick replies: the frames up to an empty frame.
fn reader_thread(mut stdout: impl Read, tx: &mpsc::Sender<Vec<u8>>) {
    let mut buf = [0u8; 4096];
    let mut reply = Vec::new();
    let mut frame_len = 0usize;
    loop {
        let n = match stdout.read(&mut buf) {
            Ok(0) | Err(_) => return,
            Ok(n) => n,
        };
        for &b in &buf[..n] {
            if b == 0 && frame_len == 0 {
                if tx.send(std::mem::take(&mut reply)).is_err() {
                    return;
                }
                continue;
            }
            reply.push(b);
            frame_len = if b == 0 { 0 } else { frame_len + 1 };
        }
    }
}

impl PilLink {
    /// Start QEMU with the firmware and send it `config`.
    pub fn start(options: &PilOptions, config: &FswConfig) -> Result<Self, PilError> {
        let elf = std::fs::read(&options.firmware).map_err(|e| PilError::FirmwareMissing {
            path: options.firmware.clone(),
            reason: e.to_string(),
        })?;
        // A 32-bit little-endian ARM ELF executable (e_ident, e_machine = 40); anything else
        // would only time out under QEMU.
        let is_arm_elf =
            elf.len() > 20 && elf[..4] == *b"\x7fELF" && elf[4] == 1 && elf[5] == 1 && elf[18..20] == [40, 0];
        if !is_arm_elf {
            return Err(PilError::FirmwareNotArmElf {
                path: options.firmware.clone(),
            });
        }
        let qemu_version = qemu_version(&options.qemu)?;
        let args: Vec<String> = qemu_base_args(&options.firmware)
            .into_iter()
            .chain(options.qemu_args.iter().cloned())
            .collect();
        let identity = PilIdentity {
            firmware: options.firmware.display().to_string(),
            firmware_bytes: elf.len() as u64,
            firmware_crc32: format!("{:08x}", crc32fast::hash(&elf)),
            qemu_version,
            qemu_command: format!("{} {}", options.qemu.display(), args.join(" ")),
        };
        let mut command = Command::new(&options.qemu);
        command
            .args(&args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0);
        die_with_parent(&mut command);
        let mut child = command.spawn().map_err(|e| PilError::QemuMissing {
            qemu: options.qemu.clone(),
            reason: e.to_string(),
        })?;
        let (stdin, stdout, stderr) = (child.stdin.take(), child.stdout.take(), child.stderr.take());
        let qemu = Qemu { child };
        let (tx, replies) = mpsc::channel();
        if let Some(out) = stdout {
            std::thread::Builder::new()
                .name("pil-rx".into())
                .spawn(move || reader_thread(out, &tx))
                .map_err(|e| PilError::QemuMissing {
                    qemu: options.qemu.clone(),
                    reason: format!("cannot start the reader thread: {e}"),
                })?;
        }
        let stderr = stderr.and_then(|mut err| {
            std::thread::Builder::new()
                .name("pil-stderr".into())
                .spawn(move || {
                    let mut text = String::new();
                    let _ = err.read_to_string(&mut text);
                    text
                })
                .ok()
        });
        let mut link = PilLink {
            qemu,
            stdin,
            replies,
            stderr,
            ticks: 0,
            exchange_period_s: FSW_DT_S / f64::from(crate::run::TickSchedule::for_fsw(config).exchanges_per_tick),
            identity,
        };
        link.send(&config_preamble(config, options.inject_panic_after_ticks)?)?;
        Ok(link)
    }

    /// The firmware and emulator of this link.
    #[must_use]
    pub fn identity(&self) -> &PilIdentity {
        &self.identity
    }

    fn time_s(&self) -> f64 {
        self.ticks as f64 * self.exchange_period_s
    }

    fn send(&mut self, bytes: &[u8]) -> Result<(), PilError> {
        let ok = self
            .stdin
            .as_mut()
            .is_some_and(|s| s.write_all(bytes).and_then(|()| s.flush()).is_ok());
        if ok {
            Ok(())
        } else {
            Err(self.stopped())
        }
    }

    /// The firmware has gone: its exit status and standard error, QEMU reaped.
    fn stopped(&mut self) -> PilError {
        self.stdin = None;
        let mut status = self.qemu.exit_within(Duration::from_secs(5));
        if status.is_none() {
            let _ = self.qemu.child.kill();
            status = self.qemu.child.wait().ok();
        }
        PilError::FirmwareStopped {
            time_s: self.time_s(),
            status,
            stderr: self.take_stderr(),
        }
    }

    fn take_stderr(&mut self) -> String {
        self.stderr.take().and_then(|h| h.join().ok()).unwrap_or_default()
    }

    /// One tick: the plant's frames in, the firmware's frames out.
    pub fn exchange(&mut self, plant_frames: &[u8]) -> Result<Vec<u8>, PilError> {
        self.send(plant_frames)?;
        let reply = match self.replies.recv_timeout(REPLY_TIMEOUT) {
            Ok(r) => r,
            Err(RecvTimeoutError::Disconnected) => return Err(self.stopped()),
            Err(RecvTimeoutError::Timeout) => {
                let _ = self.qemu.child.kill();
                return Err(PilError::Timeout {
                    time_s: self.time_s(),
                    waited: REPLY_TIMEOUT,
                });
            }
        };
        self.ticks += 1;
        Ok(reply)
    }

    /// End of the run: close the firmware's input and wait for it to exit.
    pub fn finish(mut self) -> Result<PilEnd, PilError> {
        self.stdin = None;
        let Some(status) = self.qemu.exit_within(Duration::from_secs(10)) else {
            let _ = self.qemu.child.kill();
            let stderr = self.take_stderr();
            return Err(PilError::FirmwareStopped {
                time_s: self.time_s(),
                status: None,
                stderr: format!("{stderr}(it did not exit within 10 s of the end of its input)"),
            });
        };
        let stderr = self.take_stderr();
        if !status.success() {
            return Err(PilError::BadExit { status, stderr });
        }
        Ok(PilEnd {
            report: stderr.lines().last().unwrap_or_default().to_owned(),
        })
    }
}
