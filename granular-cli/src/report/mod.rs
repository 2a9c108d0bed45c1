//! The writers of what the commands produce: Markdown and terminal tables, CSV, JSON and PNG
//! plots.

pub(crate) mod accuracy;
pub(crate) mod plot;
pub(crate) mod reproduce;
pub(crate) mod sweep;
pub(crate) mod transient;

/// CSV text with a last column `scene` holding `identity` on every row. Every field the
/// project's CSVs hold is a number or a name without commas or line breaks, so that the column
/// is appended to each line.
pub fn with_scene_column(text: &str, identity: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(k, line)| {
            let last = if k == 0 { "scene" } else { identity };
            format!("{line},{last}\n")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    /// The header gains `scene`, every row the identity, and nothing else changes.
    #[test]
    fn the_scene_column_is_the_last_of_every_line() {
        let text = "y,mu\n0.5,0.42\n1.5,0.4\n";
        assert_eq!(
            super::with_scene_column(text, "00ff"),
            "y,mu,scene\n0.5,0.42,00ff\n1.5,0.4,00ff\n"
        );
    }
}
