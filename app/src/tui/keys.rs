//! Key names: parsing the tokens of a replay script (`Enter`, `C-c`, `Char(x)`, `q`) into key
//! events.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

const NAMED: &[(&str, KeyCode)] = &[
    ("enter", KeyCode::Enter),
    ("tab", KeyCode::Tab),
    ("backtab", KeyCode::BackTab),
    ("esc", KeyCode::Esc),
    ("escape", KeyCode::Esc),
    ("up", KeyCode::Up),
    ("down", KeyCode::Down),
    ("left", KeyCode::Left),
    ("right", KeyCode::Right),
    ("home", KeyCode::Home),
    ("end", KeyCode::End),
    ("pageup", KeyCode::PageUp),
    ("pagedown", KeyCode::PageDown),
    ("backspace", KeyCode::Backspace),
    ("delete", KeyCode::Delete),
    ("space", KeyCode::Char(' ')),
];

/// A key event without modifiers.
pub fn plain(code: KeyCode) -> KeyEvent {
    KeyEvent::new(code, KeyModifiers::NONE)
}

/// Parse one token: a key name (case-insensitive: `Enter`, `Tab`, `BackTab`, `Esc`, arrows,
/// `Home`, `End`, `PageUp`, `PageDown`, `Backspace`, `Delete`, `Space`, `F1`..`F12`),
/// `Char(x)`, `C-x` / `Ctrl-x` for Control, or a single character.
pub fn parse(token: &str) -> Result<KeyEvent, String> {
    let mut chars = token.chars();
    if let (Some(c), None) = (chars.next(), chars.next()) {
        return Ok(plain(KeyCode::Char(c)));
    }
    let lower = token.to_ascii_lowercase();
    if let Some((_, code)) = NAMED.iter().find(|(n, _)| *n == lower) {
        return Ok(plain(*code));
    }
    if let Some(inner) = token
        .strip_prefix("Char(")
        .and_then(|r| r.strip_suffix(')'))
    {
        let mut c = inner.chars();
        if let (Some(ch), None) = (c.next(), c.next()) {
            return Ok(plain(KeyCode::Char(ch)));
        }
    }
    for prefix in ["c-", "ctrl-", "ctrl+"] {
        if let Some(rest) = lower.strip_prefix(prefix) {
            let mut c = rest.chars();
            if let (Some(ch), None) = (c.next(), c.next()) {
                return Ok(KeyEvent::new(KeyCode::Char(ch), KeyModifiers::CONTROL));
            }
        }
    }
    if let Some(n) = lower.strip_prefix('f').and_then(|n| n.parse::<u8>().ok()) {
        if (1..=12).contains(&n) {
            return Ok(plain(KeyCode::F(n)));
        }
    }
    Err(format!(
        "unknown key '{token}': expected a single character, Char(x), C-x, F1..F12 or one of {}",
        NAMED
            .iter()
            .map(|(n, _)| *n)
            .filter(|n| *n != "escape")
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

/// Whether the event is Ctrl-C.
pub fn is_interrupt(k: &KeyEvent) -> bool {
    k.modifiers.contains(KeyModifiers::CONTROL) && k.code == KeyCode::Char('c')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_parse_to_the_keys_they_name() {
        assert_eq!(parse("q").unwrap(), plain(KeyCode::Char('q')));
        assert_eq!(parse("Enter").unwrap(), plain(KeyCode::Enter));
        assert_eq!(parse("PAGEDOWN").unwrap(), plain(KeyCode::PageDown));
        assert_eq!(parse("Char(x)").unwrap(), plain(KeyCode::Char('x')));
        assert_eq!(parse("Char( )").unwrap(), plain(KeyCode::Char(' ')));
        assert_eq!(parse("F5").unwrap(), plain(KeyCode::F(5)));
        assert!(is_interrupt(&parse("C-c").unwrap()));
        assert!(is_interrupt(&parse("Ctrl-c").unwrap()));
        let e = parse("Entr").unwrap_err();
        assert!(e.contains("unknown key 'Entr'"), "{e}");
        assert!(parse("F13").is_err());
    }
}
