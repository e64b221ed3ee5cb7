//! One axis of a sweep's grid: a parameter and its values, in order, and how values computed
//! along an axis are tidied so that they print as the user wrote them; values on named axes,
//! and the check that a list names each value once; and the two operating conditions the
//! analyses know by their role ([`Role`]).

use serde::Serialize;

/// The operating conditions the analyses read by role, each named here once: the load the
/// rotor carries and the temperature its source holds. The stall and underspeed boundaries are
/// searched along the load, the collapse boundary along the source; a regime map puts the
/// source across and the load up; the margins move each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, fre_model::Variants)]
pub enum Role {
    /// The load torque at rest, τ0.
    Load,
    /// The source temperature, T_source.
    Source,
}

impl Role {
    /// Every role, in order.
    pub const ALL: [Role; Role::VARIANTS.len()] = Role::VARIANTS;

    /// The parameter that plays the role.
    pub fn param(self) -> &'static str {
        match self {
            Role::Load => "tau0",
            Role::Source => "t_source",
        }
    }

    /// The default bisection tolerance of a boundary along it, in its unit: 0.01 N m of load,
    /// 0.5 °C of source (a scenario's `boundary_tolerance` overrides it).
    pub fn tolerance(self) -> f64 {
        match self {
            Role::Load => 0.01,
            Role::Source => 0.5,
        }
    }

    /// The role `param` plays, if any.
    pub fn of(param: &str) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.param() == param)
    }
}

/// One axis: a parameter and its values, in order.
#[derive(Clone, Debug, Serialize)]
pub struct Axis {
    /// The parameter the axis sweeps (a numeric field of `Params`).
    pub param: String,
    /// Its unit, from the parameter table.
    pub unit: &'static str,
    /// The values, in grid order.
    pub values: Vec<f64>,
}

impl Axis {
    /// "kp (–)", "tau0 (N m)": how plots and CSV headers name the axis.
    pub fn label(&self) -> String {
        format!("{} ({})", self.param, self.unit)
    }

    /// The index of the value nearest to `x`.
    pub fn nearest(&self, x: f64) -> usize {
        let mut best = 0;
        for (i, v) in self.values.iter().enumerate() {
            if (v - x).abs() < (self.values[best] - x).abs() {
                best = i;
            }
        }
        best
    }
}

/// Rounds away the float noise of `from + i·step` (0.1·3 = 0.30000000000000004) so that axis
/// values print and compare as the user wrote them.
pub fn tidy(x: f64) -> f64 {
    let r = (x * 1e9).round() / 1e9;
    if (r - x).abs() <= 1e-12 * x.abs().max(1.0) {
        r
    } else {
        x
    }
}

/// Values on named axes, in axis order (a JSON object in that order, not alphabetical).
#[derive(Clone, Debug, PartialEq)]
pub struct AxisValues<S = String>(pub Vec<(S, f64)>);

impl<S: AsRef<str>> AxisValues<S> {
    /// The value of axis `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| n.as_ref() == name).map(|x| x.1)
    }

    /// "kp = 0.8, kd = 0.2".
    pub fn describe(&self) -> String {
        self.0
            .iter()
            .map(|(k, v)| format!("{} = {}", k.as_ref(), fre_model::number::shown(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl<S: AsRef<str> + Clone> AxisValues<S> {
    /// The values without axis `name`.
    pub fn without(&self, name: &str) -> AxisValues<S> {
        AxisValues(
            self.0
                .iter()
                .filter(|(n, _)| n.as_ref() != name)
                .cloned()
                .collect(),
        )
    }
}

impl<S: AsRef<str>> Serialize for AxisValues<S> {
    fn serialize<Z: serde::Serializer>(&self, z: Z) -> Result<Z::Ok, Z::Error> {
        use serde::ser::SerializeMap;
        let mut m = z.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k.as_ref(), v)?;
        }
        m.end()
    }
}

/// Read back from the object it is written as (`summary.json`'s designs), in its order.
impl<'de> serde::Deserialize<'de> for AxisValues {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = AxisValues;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object of axis values")
            }
            fn visit_map<M: serde::de::MapAccess<'de>>(
                self,
                mut m: M,
            ) -> Result<AxisValues, M::Error> {
                let mut out = Vec::new();
                while let Some(entry) = m.next_entry::<String, f64>()? {
                    out.push(entry);
                }
                Ok(AxisValues(out))
            }
        }
        d.deserialize_map(Visit)
    }
}

/// A role is written as its parameter's name.
impl Serialize for Role {
    fn serialize<Z: serde::Serializer>(&self, z: Z) -> Result<Z::Ok, Z::Error> {
        z.serialize_str(self.param())
    }
}

/// ... and read back from it: an error for any other name.
impl<'de> serde::Deserialize<'de> for Role {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = <String as serde::Deserialize>::deserialize(d)?;
        Role::of(&name).ok_or_else(|| {
            serde::de::Error::custom(format!("`{name}` is neither condition role's parameter"))
        })
    }
}

/// The first value of `values` that occurs in it more than once (−0 and 0 are one value), if
/// any.
pub fn repeated_value(values: &[f64]) -> Option<f64> {
    let mut seen: Vec<f64> = values.to_vec();
    seen.sort_by(f64::total_cmp);
    // total_cmp orders −0 before 0: equal neighbours by `==` catch the pair.
    let repeated = seen.windows(2).find(|w| w[0] == w[1]).map(|w| w[1])?;
    values.iter().copied().find(|&v| v == repeated)
}

#[cfg(test)]
mod role_tests {
    use super::*;

    #[test]
    fn each_role_is_a_parameter_of_the_table_named_once() {
        for role in Role::ALL {
            let unit = fre_model::Params::unit_of(role.param());
            assert!(
                !unit.is_empty(),
                "{role:?}: {} is no parameter",
                role.param()
            );
            assert_eq!(Role::of(role.param()), Some(role));
            assert!(role.tolerance() > 0.0);
        }
        assert_eq!(
            [Role::Load, Role::Source].map(|r| fre_model::Params::unit_of(r.param())),
            ["N m", "°C"]
        );
        assert_eq!(Role::of("kp"), None);
    }
}
