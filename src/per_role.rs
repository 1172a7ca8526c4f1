//! A value per joint role (ab/ad, hip, knee), written as one number when all three share
//! it: `torque_limit_nm = 18.0` or `torque_limit_nm = [18.0, 18.0, 28.0]`.
//!
//! Real quadrupeds differ by role: the Mini Cheetah's knee has an extra 1.55:1 reduction,
//! so it is stronger and slower than its hip. A value written once serialises back as one
//! number, so files written before per-role values existed read and write unchanged.

use serde::{Deserialize, Deserializer, Serialize};

/// Joint roles per leg, in joint order: ab/ad, hip, knee.
pub const NUM_ROLES: usize = 3;

/// One value for every role, or one per role (ab/ad, hip, knee).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PerRole<T> {
    All(T),
    Roles([T; NUM_ROLES]),
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for PerRole<T> {
    /// One value or three; anything else names both forms (serde's own message for an
    /// untagged enum names neither).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw<T> {
            All(T),
            Roles([T; NUM_ROLES]),
        }
        match Raw::deserialize(d) {
            Ok(Raw::All(v)) => Ok(PerRole::All(v)),
            Ok(Raw::Roles(v)) => Ok(PerRole::Roles(v)),
            Err(_) => Err(serde::de::Error::custom(
                "expected one number, or three numbers [abad, hip, knee]",
            )),
        }
    }
}

impl<T: Copy> PerRole<T> {
    /// The value of role `r` (0 ab/ad, 1 hip, 2 knee).
    #[inline]
    pub fn role(&self, r: usize) -> T {
        match self {
            PerRole::All(v) => *v,
            PerRole::Roles(v) => v[r],
        }
    }

    /// The three values in role order.
    pub fn values(&self) -> [T; NUM_ROLES] {
        std::array::from_fn(|r| self.role(r))
    }

    /// The key that names role `r`'s value in a message: `base` for one value for all,
    /// `base[r]` for three.
    pub fn key(&self, base: &str, r: usize) -> String {
        match self {
            PerRole::All(_) => base.to_string(),
            PerRole::Roles(_) => format!("{base}[{r}]"),
        }
    }

    /// The same shape with `f` applied to every value.
    pub fn map<U>(&self, f: impl Fn(T) -> U) -> PerRole<U> {
        match self {
            PerRole::All(v) => PerRole::All(f(*v)),
            PerRole::Roles(v) => PerRole::Roles(v.map(f)),
        }
    }
}

impl<T: Copy + PartialEq> PerRole<T> {
    /// One value when all three agree, otherwise three.
    pub fn from_values(v: [T; NUM_ROLES]) -> Self {
        if v.iter().all(|x| *x == v[0]) {
            PerRole::All(v[0])
        } else {
            PerRole::Roles(v)
        }
    }
}

impl PerRole<f64> {
    /// The smallest of the three values.
    pub fn min(&self) -> f64 {
        self.values().into_iter().fold(f64::INFINITY, f64::min)
    }
}

impl<T: std::fmt::Display + Copy> std::fmt::Display for PerRole<T> {
    /// `18` or `[18, 18, 28]`, as TOML writes it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PerRole::All(v) => write!(f, "{v}"),
            PerRole::Roles([a, b, c]) => write!(f, "[{a}, {b}, {c}]"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct T {
        v: PerRole<f64>,
    }

    #[test]
    fn one_number_and_three_read_back_as_written() {
        let one: T = toml::from_str("v = 18.0").unwrap();
        assert_eq!(one.v, PerRole::All(18.0));
        assert_eq!(one.v.values(), [18.0; 3]);
        assert_eq!(toml::to_string(&one).unwrap().trim(), "v = 18.0");
        let three: T = toml::from_str("v = [18.0, 18.0, 28.0]").unwrap();
        assert_eq!(three.v.role(2), 28.0);
        assert_eq!(three.v.min(), 18.0);
        let back: T = toml::from_str(&toml::to_string(&three).unwrap()).unwrap();
        assert_eq!(back, three);
        let e = toml::from_str::<T>("v = [1.0, 2.0]")
            .unwrap_err()
            .to_string();
        assert!(e.contains("three numbers [abad, hip, knee]"), "{e}");
        assert_eq!(toml::from_str::<T>("v = 18").unwrap().v, PerRole::All(18.0));
        assert_eq!(three.v.to_string(), "[18, 18, 28]");
    }

    #[test]
    fn three_equal_values_collapse_to_one() {
        assert_eq!(PerRole::from_values([2.0, 2.0, 2.0]), PerRole::All(2.0));
        assert_eq!(
            PerRole::from_values([1.0, 2.0, 2.0]),
            PerRole::Roles([1.0, 2.0, 2.0])
        );
    }
}
