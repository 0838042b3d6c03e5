//! The formats read and written: their registry ([`FORMATS`]) and detection from the content.

use crate::{xyz, FormatError};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Ply,
    /// LAS or LAZ (the `las` crate reads both).
    Las,
    E57,
    Pcd,
    Xyz,
}

/// What tankseg knows of a format besides its reader and writer (PDAL's reader info is the
/// model): each fact is stated here once and every message and list is made from it.
pub struct FormatInfo {
    pub format: Format,
    /// What messages call it.
    pub name: &'static str,
    /// The file extensions it is read and written under.
    pub extensions: &'static [&'static str],
    /// Extensions it is only read under.
    pub also_reads: &'static [&'static str],
    /// What a file of it is, for the message when a file named like one is not.
    pub expected: &'static str,
}

/// Every format tankseg reads, in the order lists name them.
pub const FORMATS: [FormatInfo; 5] = [
    FormatInfo {
        format: Format::Ply,
        name: "PLY",
        extensions: &["ply"],
        also_reads: &[],
        expected: "PLY (no 'ply' line at the start)",
    },
    FormatInfo {
        format: Format::Las,
        name: "LAS/LAZ",
        extensions: &["las", "laz"],
        also_reads: &[],
        expected: "LAS/LAZ (no 'LASF' signature)",
    },
    FormatInfo {
        format: Format::E57,
        name: "E57",
        extensions: &["e57"],
        also_reads: &[],
        expected: "E57 (no 'ASTM-E57' signature)",
    },
    FormatInfo {
        format: Format::Pcd,
        name: "PCD",
        extensions: &["pcd"],
        also_reads: &[],
        expected: "PCD (no 'VERSION' or 'FIELDS' header)",
    },
    FormatInfo {
        format: Format::Xyz,
        name: "XYZ/CSV",
        extensions: &["xyz", "csv", "txt"],
        also_reads: &["pts"],
        expected: "a text file of coordinates (no line of numbers)",
    },
];

impl Format {
    pub fn info(self) -> &'static FormatInfo {
        FORMATS
            .iter()
            .find(|f| f.format == self)
            .expect("every format is listed")
    }

    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// The format a file name's extension says (any case), if any.
    pub fn by_extension(name: &str, reading: bool) -> Option<&'static FormatInfo> {
        let ext = extension(name);
        FORMATS.iter().find(|f| {
            f.extensions.contains(&ext.as_str())
                || (reading && f.also_reads.contains(&ext.as_str()))
        })
    }

    /// The formats as a user reads them listed: "PLY, LAS/LAZ, E57, PCD, XYZ/CSV/TXT".
    pub fn list() -> String {
        FORMATS
            .iter()
            .map(|f| f.extensions.join("/").to_ascii_uppercase())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Every extension a scan may have, for a file picker: ".ply,.las,…".
    pub fn accept() -> String {
        FORMATS
            .iter()
            .flat_map(|f| f.extensions.iter().chain(f.also_reads))
            .map(|e| format!(".{e}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// A file name's extension, lower case ("" when it has none).
pub(crate) fn extension(name: &str) -> String {
    name.rsplit_once('.')
        .map(|(_, e)| e.to_ascii_lowercase())
        .unwrap_or_default()
}

/// The format of a file from its first bytes; `name` only words the message when nothing matches.
pub fn detect(head: &[u8], name: &str) -> Result<Format, FormatError> {
    if head.starts_with(b"ply") {
        return Ok(Format::Ply);
    }
    if head.starts_with(b"LASF") {
        return Ok(Format::Las);
    }
    if head.starts_with(b"ASTM-E57") {
        return Ok(Format::E57);
    }
    let text = String::from_utf8_lossy(head);
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("");
    if first.starts_with("# .PCD") || first.starts_with("VERSION") || first.starts_with("FIELDS") {
        return Ok(Format::Pcd);
    }
    if xyz::looks_like_xyz(head) {
        return Ok(Format::Xyz);
    }
    Err(FormatError::Unknown(
        match Format::by_extension(name, true) {
            Some(f) => format!(
                "the file is named .{} but is not {}",
                extension(name),
                f.expected
            ),
            None => format!(
                "not a point-cloud format tankseg reads ({})",
                Format::list()
            ),
        },
    ))
}
