//! [`Scenario::validate`]: every value of a parsed scenario in its range.

use super::{is_safe_name, Scenario, Violation, SAFE_NAME_RULE};

impl Scenario {
    /// Check every value: the `[scenario]` strings, then `InitialState::validate`,
    /// `PlantParams::validate`, `FswConfig::validate` and [`StopRule::validate`](super::StopRule::validate).
    /// Returns the first violation.
    pub fn validate(&self) -> Result<(), Violation> {
        let text = |key: &str, value: &str, expected: &str| Violation {
            key: key.to_owned(),
            value: format!("{value:?}"),
            expected: expected.to_owned(),
            numeric_value: None,
        };
        if self.meta.name.trim().is_empty() {
            return Err(text("scenario.name", &self.meta.name, "a non-empty name"));
        }
        if !is_safe_name(&self.meta.name) {
            return Err(text("scenario.name", &self.meta.name, SAFE_NAME_RULE));
        }
        let d = &self.meta.description;
        if d.trim().is_empty() || d.contains(['\n', '\r']) {
            return Err(text("scenario.description", d, "one non-empty line"));
        }
        self.initial.validate()?;
        self.plant.validate()?;
        if let Err(e) = self.fsw.validate() {
            return Err(Violation {
                key: e.key.to_owned(),
                value: e.value.to_string(),
                expected: e.expected.to_owned(),
                numeric_value: Some(f64::from(e.value)),
            });
        }
        self.stop.validate()?;
        self.validate_point_mass()?;
        // The fsw's attitude law commands the actuator the plant flies (or is off).
        use fsw::attitude::AttitudeActuator as Law;
        use plant::attitude::AttitudeActuatorKind as Kind;
        let law = self.fsw.attitude.actuator;
        let plant_kind = self.plant.attitude_actuator.kind;
        let matches = matches!(
            (law, plant_kind),
            (Law::None, _) | (Law::IdealTorque, Kind::IdealTorque) | (Law::ReactionWheels, Kind::ReactionWheels)
        );
        if !matches {
            let name = |k: Kind| match k {
                Kind::None => "none",
                Kind::IdealTorque => "ideal_torque",
                Kind::ReactionWheels => "reaction_wheels",
            };
            let law_name = match law {
                Law::None => "none",
                Law::IdealTorque => "ideal_torque",
                Law::ReactionWheels => "reaction_wheels",
            };
            return Err(text(
                "fsw.attitude.actuator",
                law_name,
                &format!(
                    "the plant's attitude actuator (`[plant.attitude_actuator] kind = \"{}\"`), or \"none\" to switch the law off",
                    name(plant_kind)
                ),
            ));
        }
        Ok(())
    }
}

impl Scenario {
    /// The point mass (3.9–3.10) has no lines, no payload and no lever arm, and takes the
    /// wind through its position only: the keys that would silently do nothing, or
    /// mislead the fsw, must say so.
    fn validate_point_mass(&self) -> Result<(), Violation> {
        if self.plant.dynamics != plant::params::Dynamics::PointMass {
            if !self.plant.point_mass.bank_profile.is_empty() {
                return Err(Violation {
                    key: "plant.point_mass.bank_profile".to_owned(),
                    value: format!("{} steps", self.plant.point_mass.bank_profile.len()),
                    expected: "no steps with the 9-DOF model (it turns by δa): set `[plant] dynamics = \"point_mass\"` or remove the profile".to_owned(),
                    numeric_value: None,
                });
            }
            return Ok(());
        }
        let refuse = |key: &str, value: &str, expected: &str| {
            Err(Violation {
                key: key.to_owned(),
                value: value.to_owned(),
                expected: format!("{expected} with `[plant] dynamics = \"point_mass\"`"),
                numeric_value: None,
            })
        };
        if self.plant.wind_application != plant::params::WindApplication::Advective {
            return refuse(
                "plant.wind_application",
                "\"aerodynamic\"",
                "\"advective\" (the point mass takes the wind through its position only, 3.10)",
            );
        }
        if !self.plant.actuators.ideal_actuators {
            return refuse(
                "plant.actuators.ideal_actuators",
                "false",
                "true (the point mass has no lines: it turns by `[plant.point_mass] bank_profile`)",
            );
        }
        if self.plant.attitude_actuator.kind != plant::attitude::AttitudeActuatorKind::None {
            return refuse(
                "plant.attitude_actuator.kind",
                "an actuator",
                "\"none\" (the point mass has no payload to point)",
            );
        }
        if self.fsw.guidance.mode != fsw::guidance::GuidanceMode::Ballistic {
            return refuse(
                "fsw.guidance.mode",
                "a steering mode",
                "\"ballistic\" (δa does not steer the point mass; its bank is imposed)",
            );
        }
        if self.fsw.wind_estimation.lever_arm_compensation {
            return refuse(
                "fsw.wind_estimation.lever_arm_compensation",
                "true",
                "false (a point has no lever arm C → P)",
            );
        }
        Ok(())
    }
}
