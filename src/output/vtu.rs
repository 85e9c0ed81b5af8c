//! ParaView output of a solution: one VTU (ASCII unstructured grid) per increment and the PVD collection.
//!
//! Kept rather than `vtkio`: we write one fixed layout (points, cells, one point and one cell array) as ASCII
//! text through `fsio::write_atomic`, and never read VTK files, so a general VTK model is more than the job needs.

use crate::error::Result;
use crate::fe::model::FeModel;
use crate::fe::results::Solution;
use crate::fsio::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// ParaView VTU (ASCII) of the model deformed by `u` with the displacement as point data.
pub fn vtu(model: &FeModel, u: &[[f64; 3]]) -> String {
    vtu_with_strain(model, u, None)
}

/// ParaView VTU (ASCII unstructured grid) of the reference mesh with point data `U` (displacement; ParaView's
/// "Warp By Vector" shows the deformed shape) and, when given, the cell data `max_principal_log_strain`.
pub(crate) fn vtu_with_strain(model: &FeModel, u: &[[f64; 3]], strain: Option<&[f64]>) -> String {
    let mut s = String::new();
    let ne = model.elements.len();
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n\
         <UnstructuredGrid>\n<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{ne}\">\n<Points>\n\
         <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        model.mesh_nodes()
    );
    // C3D8I's internal nodes are not points of the mesh.
    let nodes = &model.nodes[..model.mesh_nodes()];
    fn corners(e: &crate::fe::model::Element) -> &[usize] {
        &e.nodes[..e.kind.geometry_nodes().min(e.nodes.len())]
    }
    for x in nodes {
        let _ = writeln!(s, "{:e} {:e} {:e}", x[0], x[1], x[2]);
    }
    s.push_str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for e in &model.elements {
        let ids: Vec<String> = corners(e).iter().map(|n| n.to_string()).collect();
        let _ = writeln!(s, "{}", ids.join(" "));
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    let mut off = 0;
    for e in &model.elements {
        off += corners(e).len();
        let _ = writeln!(s, "{off}");
    }
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for e in &model.elements {
        let _ = writeln!(s, "{}", e.kind.vtk_type());
    }
    s.push_str(
        "</DataArray>\n</Cells>\n<PointData Vectors=\"U\">\n\
         <DataArray type=\"Float64\" Name=\"U\" NumberOfComponents=\"3\" format=\"ascii\">\n",
    );
    for (i, _) in nodes.iter().enumerate() {
        let d = u.get(i).copied().unwrap_or([0.0; 3]);
        let _ = writeln!(s, "{:e} {:e} {:e}", d[0], d[1], d[2]);
    }
    s.push_str("</DataArray>\n</PointData>\n");
    if let Some(e) = strain {
        s.push_str(
            "<CellData Scalars=\"max_principal_log_strain\">\n\
             <DataArray type=\"Float64\" Name=\"max_principal_log_strain\" format=\"ascii\">\n",
        );
        for i in 0..ne {
            let _ = writeln!(s, "{:e}", e.get(i).copied().unwrap_or(0.0));
        }
        s.push_str("</DataArray>\n</CellData>\n");
    }
    s.push_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// One VTU per converged increment, `<stem>_0001.vtu` …, and the ParaView collection `<stem>.pvd` (time = total
/// time); needs a solve with `SolverOptions::keep_fields`. Returns the paths written, the .pvd last.
pub fn write_vtu(sol: &Solution, model: &FeModel, stem: &Path) -> Result<Vec<std::path::PathBuf>> {
    let name = stem.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "solution".into());
    let dir = stem.parent().unwrap_or_else(|| Path::new(""));
    let mut pvd = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    let mut paths = Vec::new();
    for (k, u) in sol.fields.iter().enumerate() {
        let file = format!("{name}_{:04}.vtu", k + 1);
        let path = dir.join(&file);
        let strain = sol.element_strains.get(k).map(|v| v.as_slice());
        write_atomic(&path, vtu_with_strain(model, u, strain).as_bytes())?;
        let t = sol.increments.get(k).map(|r| r.total_time).unwrap_or(k as f64 + 1.0);
        let _ = writeln!(pvd, "<DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{file}\"/>");
        paths.push(path);
    }
    pvd.push_str("</Collection>\n</VTKFile>\n");
    let path = dir.join(format!("{name}.pvd"));
    write_atomic(&path, pvd.as_bytes())?;
    paths.push(path);
    Ok(paths)
}
