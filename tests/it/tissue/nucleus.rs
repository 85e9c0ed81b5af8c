//! Which cavity is the nucleus: the one named so, wherever it sits among the model's fluid cavities.

use kdfem::fe::{Cavity, FeModel};
use kdfem::tissue::disc::nucleus::{nucleus_source, NucleusSource};
use kdfem::tissue::disc::pressure::NP_SET;

fn with_cavities(names: &[&str]) -> FeModel {
    let cavities = names.iter().map(|n| Cavity { name: (*n).to_string(), faces: Vec::new() }).collect();
    FeModel { cavities, ..Default::default() }
}

#[test]
fn the_nucleus_is_the_cavity_named_np_not_the_first() {
    assert_eq!(nucleus_source(&with_cavities(&["CSF", "np"]), NP_SET), Some(NucleusSource::Cavity(1)));
    assert_eq!(nucleus_source(&with_cavities(&["NP", "CSF"]), NP_SET), Some(NucleusSource::Cavity(0)));
    // No cavity of that name: the first fluid cavity, as a deck with one cavity of another name has it.
    assert_eq!(nucleus_source(&with_cavities(&["NUCLEUS"]), NP_SET), Some(NucleusSource::Cavity(0)));
    assert_eq!(nucleus_source(&with_cavities(&[]), NP_SET), None);
}
