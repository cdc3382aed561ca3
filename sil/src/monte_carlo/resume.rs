//! Resuming an interrupted campaign: `interrupted.json` and the runs already flown.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::directory::read_campaign;
use super::runner::RunOutcome;
use super::{record_path, run_seed, series_path, Campaign, RunRecord};

/// The outcome of run `index` when `dir` already holds its record (a re-run of the same
/// campaign after an interruption); `None` when it has none, or one that does not read
/// back as this run's (it is then flown again and its files replaced).
pub(super) fn already_flown(dir: &Path, campaign: &Campaign, index: u64) -> Option<RunOutcome> {
    let text = std::fs::read_to_string(record_path(dir, index)).ok()?;
    let r: RunRecord = serde_json::from_str(&text).ok()?;
    let seed = run_seed(campaign.base_seed, index);
    let complete = r.index == index && r.seed == seed && (r.summary.is_none() || series_path(dir, index).is_file());
    complete.then_some((index, seed, r.error))
}

/// `interrupted.json` of a campaign directory: written when a stop signal ended the
/// campaign before all its runs were flown, removed when a run of the campaign starts.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Interruption {
    /// [`FORMAT`](super::FORMAT).
    pub format: String,
    /// The build that flew the runs recorded ([`crate::log::GIT_REVISION`]): only the same
    /// build resumes the campaign (another one flies it again from the start).
    pub git_revision: String,
    /// Runs recorded.
    pub runs_flown: u64,
    /// Runs without a record, ascending.
    pub not_flown: Vec<u64>,
    /// Of those, the runs in flight when the signal came (cut short, nothing kept).
    pub interrupted_in_flight: Vec<u64>,
    /// What to do.
    pub help: String,
}

/// Path of a campaign directory's [`Interruption`] note.
#[must_use]
pub fn interruption_path(dir: &Path) -> PathBuf {
    dir.join("interrupted.json")
}

/// Whether a campaign in `dir` resumes an interrupted one: `dir` holds the
/// [`Interruption`] note of this build and the `campaign.json` of the same campaign.
pub(super) fn resumable(dir: &Path, campaign: &Campaign) -> bool {
    let Ok(text) = std::fs::read_to_string(interruption_path(dir)) else {
        return false;
    };
    let Ok(note) = serde_json::from_str::<Interruption>(&text) else {
        tracing::warn!(
            "{}: not an interruption note; the campaign is flown from the start",
            interruption_path(dir).display()
        );
        return false;
    };
    if note.git_revision != crate::log::GIT_REVISION {
        tracing::warn!(
            "{}: the interrupted campaign was flown by revision {}, this build is {}: it is flown again from the start",
            dir.display(),
            note.git_revision,
            crate::log::GIT_REVISION
        );
        return false;
    }
    read_campaign(dir).is_ok_and(|old| old == *campaign)
}

/// The runs of a campaign that a stop signal kept from being flown: none of them has a
/// record, so running the same command again flies them (and only them, as long as the
/// directory keeps the records of the others).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Unflown {
    /// Runs in flight when the signal came, cut short after their current tick (nothing of
    /// them is kept).
    pub interrupted: Vec<u64>,
    /// Runs not started.
    pub not_started: Vec<u64>,
}

impl Unflown {
    /// No run was left unflown.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.interrupted.is_empty() && self.not_started.is_empty()
    }

    /// Every run left unflown, ascending.
    #[must_use]
    pub fn all(&self) -> Vec<u64> {
        let mut v: Vec<u64> = self.interrupted.iter().chain(&self.not_started).copied().collect();
        v.sort_unstable();
        v
    }
}
