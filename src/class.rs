//! Object classes of the method, with their MOTChallenge (MOT16) class ids.

use serde::{Deserialize, Serialize};

/// What an object is recognised as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    Car,
    Bike,
    Pedestrian,
}

impl Class {
    /// All classes, in the order of the A–L table (car, bike, pedestrian).
    pub const ALL: [Class; 3] = [Class::Car, Class::Bike, Class::Pedestrian];

    /// The MOT16 class id: 1 pedestrian, 3 car, 4 bicycle.
    pub fn mot_id(self) -> u32 {
        match self {
            Class::Pedestrian => 1,
            Class::Car => 3,
            Class::Bike => 4,
        }
    }

    /// The class of a MOT16 class id (1 pedestrian, 3 car, 4 bicycle, 5 motorbike → bike).
    pub fn from_mot_id(id: i64) -> Option<Class> {
        match id {
            1 => Some(Class::Pedestrian),
            3 => Some(Class::Car),
            4 | 5 => Some(Class::Bike),
            _ => None,
        }
    }

    /// The lower-case name used in files and the UI.
    pub fn name(self) -> &'static str {
        match self {
            Class::Car => "car",
            Class::Bike => "bike",
            Class::Pedestrian => "pedestrian",
        }
    }

    /// Parses a name (`car`, `bike`, `pedestrian`, also `person`, `bicycle`, `motorbike`).
    pub fn from_name(name: &str) -> Option<Class> {
        match name.trim().to_ascii_lowercase().as_str() {
            "car" | "vehicle" => Some(Class::Car),
            "bike" | "bicycle" | "motorbike" | "motorcycle" => Some(Class::Bike),
            "pedestrian" | "person" | "ped" => Some(Class::Pedestrian),
            _ => None,
        }
    }
}

impl std::fmt::Display for Class {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
