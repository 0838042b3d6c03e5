//! Text from files (header lines, names) on the terminal: control characters are shown escaped,
//! never sent raw, so a file cannot retitle the terminal, clear it or move its cursor.

/// `s` with every control character (C0, DEL, C1) written as its `\u{…}` escape; tabs kept.
pub fn printable(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_control() && c != '\t' && c != '\n' {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    out
}

/// `s` in lines of at most `width` characters, broken between words (a longer word stands alone).
pub fn wrapped(s: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in s.split_whitespace() {
        match lines.last_mut() {
            Some(line) if line.chars().count() + 1 + word.chars().count() <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    #[test]
    fn wraps_between_words() {
        assert_eq!(
            super::wrapped("a bb ccc dddd  eeeee", 6),
            ["a bb", "ccc", "dddd", "eeeee"]
        );
        assert!(super::wrapped(" ", 6).is_empty());
    }

    #[test]
    fn escapes_terminal_controls() {
        let hostile = "bad header '\u{1b}]0;pwned\u{7}\u{1b}[2J' \u{9b}31m";
        let shown = super::printable(hostile);
        assert!(!shown.chars().any(|c| c.is_control()), "{shown}");
        assert_eq!(
            shown,
            "bad header '\\u{1b}]0;pwned\\u{7}\\u{1b}[2J' \\u{9b}31m"
        );
        assert_eq!(super::printable("Δx1 4.85 m\ttab"), "Δx1 4.85 m\ttab");
    }
}
