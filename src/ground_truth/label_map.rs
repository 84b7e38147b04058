//! Label names of other tools mapped onto ours when ground truth is read (CVAT tracks):
//! `truck`, `bus` and `van` are read as `car` by default; `--label-map truck=car,tram=ignore`
//! replaces the defaults. Names are compared without case. Our own names (and their synonyms,
//! [`Label::from_name`]) are always recognised.

use super::model::Label;
use crate::{Error, Result};
use std::collections::BTreeMap;

/// Other names → our labels.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelMap(pub BTreeMap<String, Label>);

impl Default for LabelMap {
    fn default() -> Self {
        Self(
            ["truck", "bus", "van"]
                .into_iter()
                .map(|n| (n.to_string(), Label::Car))
                .collect(),
        )
    }
}

impl LabelMap {
    /// Parses `name=label,name=label` (labels: car, bike, pedestrian, ignore); empty: no map.
    pub fn parse(spec: &str) -> Result<Self> {
        let mut m = BTreeMap::new();
        for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (from, to) = part.split_once('=').ok_or_else(|| {
                Error::Invalid(format!(
                    "label map '{part}': expected NAME=LABEL, e.g. truck=car"
                ))
            })?;
            let label = Label::from_name(to).ok_or_else(|| {
                Error::Invalid(format!(
                    "label map '{part}': '{}' is not car, bike, pedestrian or ignore",
                    to.trim()
                ))
            })?;
            m.insert(from.trim().to_ascii_lowercase(), label);
        }
        Ok(Self(m))
    }

    /// Our label for a name: ours first, then the map.
    pub fn label_of(&self, name: &str) -> Option<Label> {
        Label::from_name(name).or_else(|| self.0.get(&name.trim().to_ascii_lowercase()).copied())
    }

    /// Whether a name is read through the map (not one of ours).
    pub fn is_mapped(&self, name: &str) -> bool {
        Label::from_name(name).is_none() && self.label_of(name).is_some()
    }

    /// The map as people read it: `truck → car, bus → car, van → car`.
    pub fn describe(&self) -> String {
        if self.0.is_empty() {
            return "none".into();
        }
        self.0
            .iter()
            .map(|(k, v)| format!("{k} → {}", v.name()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_and_parsed_maps() {
        let d = LabelMap::default();
        assert_eq!(d.label_of("Truck"), Some(Label::Car));
        assert_eq!(d.label_of("person"), Some(Label::Pedestrian));
        assert_eq!(d.label_of("tram"), None);
        assert!(d.is_mapped("bus") && !d.is_mapped("car"));
        assert_eq!(d.describe(), "bus → car, truck → car, van → car");
        let m = LabelMap::parse("tram=ignore, Lorry = car").unwrap();
        assert_eq!(m.label_of("lorry"), Some(Label::Car));
        assert_eq!(m.label_of("truck"), None);
        assert!(LabelMap::parse("tram").is_err());
        assert!(LabelMap::parse("tram=boat")
            .unwrap_err()
            .to_string()
            .contains("boat"));
    }
}
