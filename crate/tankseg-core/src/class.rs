//! The contract's segment classes (../shared/contracts/segmentation-output.md, "labels") in one
//! place: the label code, the report key, the name a user reads, the colour of the view and the
//! files, and the LAS classification. Every crate and the page take them from here (the page
//! through the wasm modules), as PDAL takes its classes from its one `ClassLabel` enum.

use crate::tank::HullSurface;
use serde::Serialize;

/// One segment class; its discriminant is the contract's label code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Class {
    /// Other internal structure: pipes, brackets, ladders.
    Other = 0,
    Bottom = 1,
    Deck = 2,
    OuterSideShell = 3,
    /// The longitudinal bulkhead.
    InnerSide = 4,
    ForeBulkhead = 5,
    AftBulkhead = 6,
    Hopper = 7,
    /// A webframe's web and face plate (instance: its 1-based index in the report's order).
    Webframe = 8,
    /// A stringer deck's plate and face plate (instance: its 1-based index, top first).
    StringerDeck = 9,
    /// Longitudinals on the hull plates and vertical stiffeners on the bulkheads.
    Stiffener = 10,
    /// Removed as noise or invalid.
    Noise = 255,
}

impl Class {
    /// Every class, in code order (noise last): the order of the legend and of the palette slots.
    pub const ALL: [Class; 12] = [
        Class::Other,
        Class::Bottom,
        Class::Deck,
        Class::OuterSideShell,
        Class::InnerSide,
        Class::ForeBulkhead,
        Class::AftBulkhead,
        Class::Hopper,
        Class::Webframe,
        Class::StringerDeck,
        Class::Stiffener,
        Class::Noise,
    ];

    /// The per-point label code.
    pub fn code(self) -> u8 {
        self as u8
    }

    pub fn from_code(code: u8) -> Option<Class> {
        match code {
            0..=10 => Some(Class::ALL[code as usize]),
            255 => Some(Class::Noise),
            _ => None,
        }
    }

    /// Position in [`Class::ALL`] (the view's palette slot): the code, and 11 for noise.
    pub fn slot(self) -> usize {
        Class::ALL.iter().position(|&c| c == self).expect("in ALL")
    }

    /// The slot a stored label code is drawn with (unknown codes as noise).
    pub fn slot_of_code(code: u8) -> usize {
        Class::from_code(code).unwrap_or(Class::Noise).slot()
    }

    /// The class whose [`Class::key`] is `key`.
    pub fn from_key(key: &str) -> Option<Class> {
        Class::ALL.iter().copied().find(|c| c.key() == key)
    }

    /// The key in report.json (the hull's keys, and a deformation's `surface`).
    pub fn key(self) -> &'static str {
        match self {
            Class::Other => "other",
            Class::Bottom => "bottom",
            Class::Deck => "deck",
            Class::OuterSideShell => "outer_side_shell",
            Class::InnerSide => "inner_side",
            Class::ForeBulkhead => "fore_bulkhead",
            Class::AftBulkhead => "aft_bulkhead",
            Class::Hopper => "hopper",
            Class::Webframe => "webframe",
            Class::StringerDeck => "stringer_deck",
            Class::Stiffener => "stiffener",
            Class::Noise => "noise",
        }
    }

    /// What a user reads in the legend and the tables.
    pub fn name(self) -> &'static str {
        match self {
            Class::Other => "Other structure",
            Class::Bottom => "Bottom",
            Class::Deck => "Deck",
            Class::OuterSideShell => "Outer side shell",
            Class::InnerSide => "Inner side",
            Class::ForeBulkhead => "Fore bulkhead",
            Class::AftBulkhead => "Aft bulkhead",
            Class::Hopper => "Hopper plate",
            Class::Webframe => "Webframe",
            Class::StringerDeck => "Stringer deck",
            Class::Stiffener => "Longitudinal stiffener",
            Class::Noise => "Noise / removed",
        }
    }

    /// sRGB colour of the class in the view, the legend and the labels LAS/LAZ.
    pub fn colour(self) -> [u8; 3] {
        match self {
            Class::Other => [0x8c, 0x8c, 0x8c],
            Class::Bottom => [0x3b, 0x6f, 0xd6],
            Class::Deck => [0x2f, 0xb3, 0xc9],
            Class::OuterSideShell => [0xe0, 0xa2, 0x1b],
            Class::InnerSide => [0x8e, 0x5b, 0xd0],
            Class::ForeBulkhead => [0x40, 0xb0, 0x4a],
            Class::AftBulkhead => [0x9b, 0xd1, 0x4a],
            Class::Hopper => [0xe8, 0x68, 0x2c],
            Class::Webframe => [0xe2, 0x3b, 0x5a],
            Class::StringerDeck => [0xf2, 0xe1, 0x4c],
            Class::Stiffener => [0xb9, 0xa4, 0x8a],
            Class::Noise => [0x4a, 0x4a, 0x55],
        }
    }

    /// The LAS classification written for the class: 64 + code in the user-definable range
    /// (64–74), and noise as ASPRS class 7 ("low point, noise"), which CloudCompare and Potree
    /// already hide as noise.
    pub fn las_class(self) -> u8 {
        match self {
            Class::Noise => 7,
            c => 64 + c.code(),
        }
    }

    /// The class a LAS classification stands for (inverse of [`Class::las_class`]).
    pub fn from_las_class(class: u8) -> Option<Class> {
        Class::ALL.into_iter().find(|c| c.las_class() == class)
    }

    /// Whether the pipeline fits a plane for the class: the hull surfaces, webframes and stringer
    /// decks.
    pub fn is_fitted_plate(self) -> bool {
        self.hull_surface().is_some() || matches!(self, Class::Webframe | Class::StringerDeck)
    }

    /// The hull surface this class is, if it is one.
    pub fn hull_surface(self) -> Option<HullSurface> {
        HullSurface::ALL.into_iter().find(|h| h.class() == self)
    }

    /// The table the page builds its legend and palette from (JSON through the wasm modules).
    pub fn table() -> Vec<ClassInfo> {
        Class::ALL
            .iter()
            .map(|&c| {
                let [r, g, b] = c.colour();
                ClassInfo {
                    slot: c.slot(),
                    code: c.code(),
                    key: c.key(),
                    name: c.name(),
                    colour: format!("#{r:02x}{g:02x}{b:02x}"),
                    hull: c.hull_surface().is_some(),
                }
            })
            .collect()
    }
}

/// Serialises a type by its `key()` and reads it back by its `from_key`, as report.json writes it;
/// displays it as its key, and lets it be compared with it (`d.surface == "inner_side"`).
macro_rules! by_key {
    ($t:ty, $what:literal) => {
        impl serde::Serialize for $t {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.key())
            }
        }

        impl<'de> serde::Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let key = String::deserialize(d)?;
                <$t>::from_key(&key)
                    .ok_or_else(|| serde::de::Error::custom(format!("unknown {} `{key}`", $what)))
            }
        }

        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.key())
            }
        }

        impl PartialEq<str> for $t {
            fn eq(&self, key: &str) -> bool {
                self.key() == key
            }
        }

        impl PartialEq<&str> for $t {
            fn eq(&self, key: &&str) -> bool {
                self.key() == *key
            }
        }

        impl PartialEq<String> for $t {
            fn eq(&self, key: &String) -> bool {
                self.key() == key
            }
        }
    };
}
pub(crate) use by_key;

by_key!(Class, "class");

/// One row of [`Class::table`].
#[derive(Clone, Debug, Serialize)]
pub struct ClassInfo {
    pub slot: usize,
    pub code: u8,
    pub key: &'static str,
    pub name: &'static str,
    /// `#rrggbb`.
    pub colour: String,
    /// A hull surface (its key is one of report.json's `hull` keys).
    pub hull: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_slots_and_las_classes_round_trip() {
        for (slot, c) in Class::ALL.into_iter().enumerate() {
            assert_eq!(Class::from_code(c.code()), Some(c));
            assert_eq!(c.slot(), slot);
            assert_eq!(Class::from_las_class(c.las_class()), Some(c));
        }
        assert_eq!(Class::slot_of_code(200), Class::Noise.slot());
        // The contract's codes.
        assert_eq!(Class::Webframe.code(), 8);
        assert_eq!(Class::StringerDeck.code(), 9);
        assert_eq!(Class::Stiffener.code(), 10);
        assert_eq!(Class::Noise.code(), 255);
    }

    #[test]
    fn hull_classes_are_the_hull_surfaces() {
        for h in HullSurface::ALL {
            assert_eq!(h.class().hull_surface(), Some(h));
            assert_eq!(h.key(), h.class().key());
        }
        assert_eq!(Class::Webframe.hull_surface(), None);
    }

    /// Classes and hull surfaces are written and read by their keys, as report.json has them, in
    /// maps too (ordered by key), and a key no class has is refused naming it.
    #[test]
    fn keys_are_what_report_json_writes_and_reads() {
        use crate::HullSurface;
        use std::collections::BTreeMap;
        assert_eq!(
            serde_json::to_string(&Class::StringerDeck).unwrap(),
            "\"stringer_deck\""
        );
        let map: BTreeMap<HullSurface, u8> = HullSurface::ALL.iter().map(|&h| (h, 1)).collect();
        let json = serde_json::to_string(&map).unwrap();
        assert!(
            json.starts_with("{\"aft_bulkhead\":1,\"bottom\":1,"),
            "{json}"
        );
        let back: BTreeMap<HullSurface, u8> = serde_json::from_str(&json).unwrap();
        assert_eq!(back, map);
        assert_eq!(back["inner_side"], 1);
        for c in Class::ALL {
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(serde_json::from_str::<Class>(&json).unwrap(), c);
            assert!(c == c.key());
            assert_eq!(format!("{c}"), c.key());
        }
        let e = serde_json::from_str::<HullSurface>("\"webframe\"").unwrap_err();
        assert!(
            e.to_string().contains("unknown hull surface `webframe`"),
            "{e}"
        );
    }
}
