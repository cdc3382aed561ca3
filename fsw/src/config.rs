//! Flight-software parameters: one documented struct, checked once.

/// Parameters of the flight software. Keys are stable: scenario files name them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FswConfig {
    /// [s] A navigation fix older than this is stale. Default 0.5 (5 fix periods), range (0, 60].
    pub nav_fix_timeout_s: f32,
}

impl Default for FswConfig {
    fn default() -> Self {
        Self { nav_fix_timeout_s: 0.5 }
    }
}

/// A parameter out of its range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ConfigError {
    /// `nav_fix_timeout_s` not in (0, 60].
    NavFixTimeout,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::NavFixTimeout => f.write_str("nav_fix_timeout_s must be in (0, 60] s"),
        }
    }
}

impl FswConfig {
    /// Check every parameter against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let t = self.nav_fix_timeout_s;
        if !(t > 0.0 && t <= 60.0) {
            return Err(ConfigError::NavFixTimeout);
        }
        Ok(())
    }
}
