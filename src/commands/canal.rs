//! `--tissue canal` on the command line: which grades, on which mesh, and each grade's temperature calibrated on
//! the heated L4 foramen ring before its deck is written (docs/theory/canal.md).

use crate::error::Result;
use crate::tissue::canal::mesh::CanalMeshOptions;
use crate::tissue::canal::ring::{calibrate_grade, RingMesh};
use crate::tissue::canal::GRADE_REDUCTION_MM;
use crate::translate::canal::CanalOptions;
use std::path::{Path, PathBuf};

/// The stenosis grades to write (`--grade`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Grades {
    /// One grade, 0, 1 or 2.
    One(u8),
    /// Grades 0, 1 and 2, one deck each.
    #[default]
    All,
}

impl Grades {
    /// The grades, in order.
    pub fn list(self) -> Vec<u8> {
        match self {
            Grades::One(g) => vec![g],
            Grades::All => vec![0, 1, 2],
        }
    }
}

/// The canal mesh by name (`--canal-mesh`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CanalMesh {
    /// [`CanalMeshOptions::coarse`]: 16 round, 10 mm stations.
    Coarse,
    /// The default mesh: 16 round, 2 mm stations (1 mm over the segment), two layers in the CE and fat.
    #[default]
    Default,
    /// The default refined by two.
    Fine,
}

impl CanalMesh {
    /// Its options.
    pub fn options(self) -> CanalMeshOptions {
        match self {
            CanalMesh::Coarse => CanalMeshOptions::coarse(),
            CanalMesh::Default => CanalMeshOptions::default(),
            CanalMesh::Fine => CanalMeshOptions::default().refined(2),
        }
    }
}

/// Each grade's canal options, its ring temperature calibrated (grade 0 stays at T = 0).
pub fn grade_options(grades: Grades, mesh: CanalMeshOptions) -> Result<Vec<CanalOptions>> {
    grades
        .list()
        .into_iter()
        .map(|grade| {
            let mut o = CanalOptions { mesh, grade, ..CanalOptions::default() };
            let target = GRADE_REDUCTION_MM[grade.min(2) as usize];
            o.temperature = calibrate_grade(&o.ring(), &RingMesh::default(), target)?.temperature;
            Ok(o)
        })
        .collect()
}

/// The deck of one grade: `output` itself for a single grade, `<stem>_grade<g>.inp` beside it for several.
pub fn grade_path(output: &Path, grade: u8, several: bool) -> PathBuf {
    if !several {
        return output.to_path_buf();
    }
    let stem = output.file_stem().and_then(|s| s.to_str()).unwrap_or("canal");
    let ext = output.extension().and_then(|s| s.to_str()).unwrap_or("inp");
    output.with_file_name(format!("{stem}_grade{grade}.{ext}"))
}

/// `kdfem translate --tissue canal`: one deck per grade, every grade's temperature found before any is written.
pub fn translate(
    a: &super::TranslateArgs,
    grades: Grades,
    mesh: CanalMesh,
    read: &super::MsdReadArgs,
) -> Result<String> {
    use std::fmt::Write as _;
    if a.dialect != crate::inp::Dialect::Abaqus {
        return Err(crate::Error::usage(
            "--tissue canal writes the abaqus dialect only (the calculix variant is not built yet)",
        ));
    }
    let list = grades.list();
    let several = list.len() > 1;
    let paths: Vec<PathBuf> = list.iter().map(|&g| grade_path(&a.output, g, several)).collect();
    let inputs: Vec<&Path> =
        std::iter::once(a.input.as_path()).chain(a.mesh.iter().map(PathBuf::as_path)).chain(read.inputs()).collect();
    let outputs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    crate::fsio::check_outputs(&outputs, &inputs)?;
    let read = read.options()?;
    let mut decks = Vec::new();
    for (o, path) in grade_options(grades, mesh.options())?.into_iter().zip(&paths) {
        let (deck, h, _) = super::build_deck_read(a, &crate::translate::Tissue::Canal(o), &read)?;
        decks.push((o, path, deck, h));
    }
    let mut s = String::new();
    for (o, path, deck, h) in &decks {
        super::write_deck(deck, a.dialect, path)?;
        if !s.is_empty() {
            s.push('\n');
        }
        s.push_str(&super::summary_of(deck, h, path, a.dialect));
        let _ = write!(s, "\n  canal grade {}: L4 foramen ring at T = {:.5} in step Stenose", o.grade, o.temperature);
    }
    Ok(s)
}
