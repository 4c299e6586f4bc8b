//! Service names: `<prefix>/<scene>/<topic>`, one namespace per running scene.
//!
//! The default prefix is [`DEFAULT_PREFIX`] (`beamskel`), so the paper's ring runs under
//! `beamskel/ring/anchors`, `beamskel/ring/device`, ... Tests override the prefix with a unique
//! string (e.g. `test-<pid>-<n>`) so parallel test runs never share a service.

/// The default namespace prefix.
pub const DEFAULT_PREFIX: &str = "beamskel";

/// The topics of the system (docs/wire.md §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    /// Anchor displacements, forces and contact regions, every servo tick.
    Anchors,
    /// Device state and commanded force, every servo tick.
    Device,
    /// Loop statistics, 10 Hz.
    Telemetry,
    /// The scene snapshot blob, once, history 1.
    Scene,
    /// The deformed mesh, graphics rate (mesh-worker).
    Mesh,
}

impl Topic {
    /// Every topic, in table order.
    pub const ALL: [Topic; 5] = [
        Topic::Anchors,
        Topic::Device,
        Topic::Telemetry,
        Topic::Scene,
        Topic::Mesh,
    ];

    /// The last path component of the topic's service name.
    pub const fn as_str(self) -> &'static str {
        match self {
            Topic::Anchors => "anchors",
            Topic::Device => "device",
            Topic::Telemetry => "telemetry",
            Topic::Scene => "scene",
            Topic::Mesh => "mesh",
        }
    }
}

/// Why a namespace could not be formed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ServiceNameError {
    /// The prefix or scene name is empty. Fix: give a non-empty name.
    #[error("the {what} is empty; give a non-empty name")]
    Empty {
        /// `"prefix"` or `"scene name"`.
        what: &'static str,
    },
    /// The prefix or scene name has a character outside `[A-Za-z0-9_.-]` (the prefix may also
    /// contain `/`). Fix: rename it.
    #[error("the {what} {name:?} contains {bad:?}; use only letters, digits, '_', '-' and '.'")]
    BadCharacter {
        /// `"prefix"` or `"scene name"`.
        what: &'static str,
        /// The offending name.
        name: String,
        /// The first bad character.
        bad: char,
    },
    /// The full name is longer than iceoryx2 allows. Fix: shorten prefix or scene name.
    #[error("service name {name:?} is longer than {max} bytes; shorten the prefix or scene name")]
    TooLong {
        /// The full service name.
        name: String,
        /// The limit \[bytes\].
        max: usize,
    },
}

/// The namespace of one running scene.
///
/// # Example
///
/// ```
/// use shm_protocol::{ServiceNames, Topic};
/// let n = ServiceNames::new("beamskel", "ring")?;
/// assert_eq!(n.name(Topic::Anchors), "beamskel/ring/anchors");
/// assert!(ServiceNames::new("beamskel", "my ring").is_err()); // space
/// # Ok::<(), shm_protocol::ServiceNameError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    prefix: String,
    scene: String,
}

/// iceoryx2's service-name capacity, minus room for the longest topic.
const MAX_NAME: usize = 255;

impl ServiceNames {
    /// A namespace `<prefix>/<scene>`.
    ///
    /// # Errors
    ///
    /// [`ServiceNameError`] when a part is empty, has a bad character or the name is too long.
    pub fn new(prefix: &str, scene: &str) -> Result<Self, ServiceNameError> {
        check("prefix", prefix, true)?;
        check("scene name", scene, false)?;
        let me = Self {
            prefix: prefix.trim_end_matches('/').to_owned(),
            scene: scene.to_owned(),
        };
        let longest = me.name(Topic::Telemetry);
        if longest.len() > MAX_NAME {
            return Err(ServiceNameError::TooLong {
                name: longest,
                max: MAX_NAME,
            });
        }
        Ok(me)
    }

    /// The namespace under the default prefix.
    ///
    /// # Errors
    ///
    /// As [`ServiceNames::new`].
    pub fn for_scene(scene: &str) -> Result<Self, ServiceNameError> {
        Self::new(DEFAULT_PREFIX, scene)
    }

    /// The full service name of `topic`.
    pub fn name(&self, topic: Topic) -> String {
        format!("{}/{}/{}", self.prefix, self.scene, topic.as_str())
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The scene name.
    pub fn scene(&self) -> &str {
        &self.scene
    }
}

fn check(what: &'static str, name: &str, slash_ok: bool) -> Result<(), ServiceNameError> {
    if name.trim_matches('/').is_empty() {
        return Err(ServiceNameError::Empty { what });
    }
    if let Some(bad) = name.chars().find(|c| {
        !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') || (slash_ok && *c == '/'))
    }) {
        return Err(ServiceNameError::BadCharacter {
            what,
            name: name.to_owned(),
            bad,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_prefix_scene_topic() {
        let n = ServiceNames::new("test/42/", "ring").unwrap();
        assert_eq!(n.name(Topic::Scene), "test/42/ring/scene");
        assert_eq!(n.prefix(), "test/42");
    }

    #[test]
    fn bad_names_are_rejected() {
        assert_eq!(
            ServiceNames::new("", "ring"),
            Err(ServiceNameError::Empty { what: "prefix" })
        );
        assert!(matches!(
            ServiceNames::new("a", "ri/ng"),
            Err(ServiceNameError::BadCharacter { bad: '/', .. })
        ));
        let long = "x".repeat(300);
        assert!(matches!(
            ServiceNames::new("a", &long),
            Err(ServiceNameError::TooLong { .. })
        ));
    }
}
