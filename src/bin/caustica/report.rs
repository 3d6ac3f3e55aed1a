//! Error and warning rendering: `file:line:col: message`, the offending source line with a
//! caret under the span, and a hint.

use std::io::IsTerminal;

use caustica::scene::{SceneError, SourceLocation, error::SceneWarning};

fn styled(code: &str, text: &str) -> String {
    if std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none() {
        format!("\x1b[{code}m{text}\x1b[0m")
    } else {
        text.to_string()
    }
}

/// The source line of a location with a caret line under its span.
fn snippet(loc: &SourceLocation) -> Option<String> {
    let text = &loc.file.text;
    if text.is_empty() {
        return None;
    }
    let line_start = text[..loc.offset.min(text.len())].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[line_start..].find('\n').map(|i| line_start + i).unwrap_or(text.len());
    let line = &text[line_start..line_end];
    // keep long lines readable: show at most 120 characters around the span
    let col = loc.col.saturating_sub(1) as usize;
    let chars: Vec<char> = line.chars().collect();
    let from = col.saturating_sub(60);
    let to = (from + 120).min(chars.len());
    let shown: String = chars[from..to].iter().collect::<String>().replace('\t', " ");
    let width =
        loc.file.text[loc.offset..(loc.offset + loc.len).min(line_end.max(loc.offset))].chars().count().clamp(1, 80);
    let gutter = loc.line.to_string();
    let pad = " ".repeat(gutter.len());
    Some(format!(
        "{pad} |\n{gutter} | {shown}\n{pad} | {}{}",
        " ".repeat(col - from),
        styled("1;31", &"^".repeat(width))
    ))
}

/// Prints a scene error to stderr.
pub fn print_scene_error(e: &SceneError) {
    let head = match &e.location {
        Some(l) => format!("{l}: {}", e.message),
        None => e.message.clone(),
    };
    say!("{} {head}", styled("1;31", "error:"));
    if let Some(s) = e.location.as_ref().and_then(snippet) {
        say!("{s}");
    }
    if let Some(h) = &e.hint {
        say!("  {} {h}", styled("1;36", "hint:"));
    }
}

/// Prints a warning to stderr.
pub fn print_warning(w: &SceneWarning) {
    say!("{} {w}", styled("1;33", "warning:"));
}

/// Prints a plain error message to stderr.
pub fn print_error(msg: &str) {
    say!("{} {msg}", styled("1;31", "error:"));
}

/// Writes a command's results to standard output. A closed pipe (`caustica info … | head`) is
/// the reader's choice, not an error: the rest is dropped quietly instead of panicking as
/// `println!` would.
pub fn print_stdout(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}
