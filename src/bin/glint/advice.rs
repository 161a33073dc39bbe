//! Command-line advice added to the library's errors: the library says what is wrong, the command
//! line says which command or flag puts it right.

use std::path::{Component, Path};

use glint::checkpoint::{CheckpointError, CheckpointProblem};
use glint::mesh_io::MeshError;
use glint::SceneError;

use crate::Failure;

/// The script that fetches the meshes under `assets/`.
pub const FETCH_ASSETS: &str = "bash scripts/fetch-assets.sh";

/// A scene that cannot be loaded (exit 2); a missing mesh under an `assets/` folder gets the hint
/// to fetch the assets.
pub fn scene_failure(error: SceneError) -> Failure {
    let missing_asset = match &error {
        SceneError::Mesh { source, .. } => matches!(
            source.as_ref(),
            MeshError::Io { path, source }
                if source.kind() == std::io::ErrorKind::NotFound && under_assets(path)
        ),
        _ => false,
    };
    let hint = missing_asset.then(|| {
        format!(
            "; the meshes under assets/ are not in the repository: fetch them with \
             `{FETCH_ASSETS}` (needs npm, node and tar)"
        )
    });
    Failure::usage(format!("{error}{}", hint.unwrap_or_default()))
}

/// A `--resume` checkpoint that cannot be used (exit 2), with what to do instead.
pub fn resume_failure(error: CheckpointError) -> Failure {
    let advice = match error.problem {
        CheckpointProblem::UnsupportedVersion(_) | CheckpointProblem::Corrupt(_) => {
            " — render afresh without --resume"
        }
        CheckpointProblem::Mismatch(_) => {
            " — resume with the same scene and settings, or render afresh without --resume"
        }
        _ => "",
    };
    Failure::usage(format!("{error}{advice}"))
}

fn under_assets(path: &Path) -> bool {
    path.components()
        .any(|c| matches!(c, Component::Normal(name) if name == "assets"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_paths_with_an_assets_folder_get_the_hint() {
        assert!(under_assets(Path::new("examples/../assets/bunny.ply")));
        assert!(under_assets(Path::new("/x/assets/dragon.ply.gz")));
        assert!(!under_assets(Path::new("meshes/assets.ply")));
        assert!(!under_assets(Path::new("my-assets/bunny.ply")));
    }
}
