//! The contract's segment classes as other tools see them: the colour of each label (the page's
//! legend uses the same, in `web/classes.js`) and the LAS classification code written for it.

/// (label, name, sRGB colour) for labels 0–10 and 255 (noise).
pub const CLASSES: [(u8, &str, [u8; 3]); 12] = [
    (0, "Other structure", [0x8c, 0x8c, 0x8c]),
    (1, "Bottom", [0x3b, 0x6f, 0xd6]),
    (2, "Deck", [0x2f, 0xb3, 0xc9]),
    (3, "Outer side shell", [0xe0, 0xa2, 0x1b]),
    (4, "Inner side", [0x8e, 0x5b, 0xd0]),
    (5, "Fore bulkhead", [0x40, 0xb0, 0x4a]),
    (6, "Aft bulkhead", [0x9b, 0xd1, 0x4a]),
    (7, "Hopper plate", [0xe8, 0x68, 0x2c]),
    (8, "Webframe", [0xe2, 0x3b, 0x5a]),
    (9, "Stringer deck", [0xf2, 0xe1, 0x4c]),
    (10, "Longitudinal stiffener", [0xb9, 0xa4, 0x8a]),
    (255, "Noise / removed", [0x4a, 0x4a, 0x55]),
];

/// Colour of a label (unknown labels get noise's).
pub fn colour(label: u8) -> [u8; 3] {
    CLASSES
        .iter()
        .find(|c| c.0 == label)
        .map_or(CLASSES[11].2, |c| c.2)
}

/// LAS classification for a label: 64 + label in the user-definable range (64–74), and noise as
/// ASPRS class 7 ("low point, noise"), which CloudCompare and Potree already hide as noise.
pub fn las_class(label: u8) -> u8 {
    if label <= 10 {
        64 + label
    } else {
        7
    }
}

/// The label a LAS classification stands for (inverse of [`las_class`]).
pub fn label_of_las_class(class: u8) -> Option<u8> {
    match class {
        64..=74 => Some(class - 64),
        7 => Some(255),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The page's legend and the files we write must show the same colours.
    #[test]
    fn the_page_uses_the_same_colours() {
        let js = include_str!("../../../web/classes.js");
        for (label, name, rgb) in CLASSES {
            let hex = format!("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2]);
            let entry = format!("label: {label}, name: '{name}', colour: '{hex}'");
            assert!(js.contains(&entry), "web/classes.js lacks {entry}");
        }
    }

    #[test]
    fn las_codes_round_trip() {
        for (label, _, _) in CLASSES {
            assert_eq!(label_of_las_class(las_class(label)), Some(label));
        }
    }
}
