//! The README sections fre generates, each between its two markers: the reproduction tables
//! (`fre reproduce --update-readme`) and the parameter reference (`fre params
//! --update-readme`).

/// The documents whose sections fre generates, under the repository `root`: README.md, then
/// every `docs/*.md` in name order (`fre readme` rewrites them; the tests read them).
pub fn documents(root: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut docs = vec![root.join("README.md")];
    if let Ok(entries) = std::fs::read_dir(root.join("docs")) {
        let mut guides: Vec<_> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "md"))
            .collect();
        guides.sort();
        docs.extend(guides);
    }
    docs
}

/// The two markers around one generated section.
#[derive(Clone, Copy, Debug)]
pub struct Section {
    pub begin: &'static str,
    pub end: &'static str,
}

/// `fre reproduce`'s claims tables and traces.
pub const REPRODUCTION: Section = Section {
    begin: "<!-- fre reproduce: begin -->",
    end: "<!-- fre reproduce: end -->",
};

/// `fre params`'s table.
pub const PARAMETERS: Section = Section {
    begin: "<!-- fre params: begin -->",
    end: "<!-- fre params: end -->",
};

impl Section {
    /// The text between the markers of `readme`; None without them.
    pub fn current<'a>(&self, readme: &'a str) -> Option<&'a str> {
        let start = readme.find(self.begin)? + self.begin.len();
        let end = readme[start..].find(self.end)? + start;
        Some(&readme[start..end])
    }

    /// `readme` with the text between the markers replaced by `body`; None without markers.
    pub fn replace(&self, readme: &str, body: &str) -> Option<String> {
        let start = readme.find(self.begin)? + self.begin.len();
        let end = readme[start..].find(self.end)? + start;
        Some(format!(
            "{}\n{}\n{}",
            &readme[..start],
            body.trim_end(),
            &readme[end..]
        ))
    }
}
