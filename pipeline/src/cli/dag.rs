//! `springwing dag`: the stage graph as text, Graphviz dot or Mermaid.
use std::process::ExitCode;

use anyhow::Result;
use springwing::engine::Project;
use springwing::stage::Input;

use super::DagFormat;

pub fn dag(project: &Project, format: DagFormat) -> Result<ExitCode> {
    let order = project.topo_order(&project.all_names())?;
    match format {
        DagFormat::Text => {
            for name in &order {
                let s = project.stage(name)?;
                let ins: Vec<String> = s.inputs.iter().map(|i| i.id()).collect();
                println!(
                    "{name}\n    in:  {}\n    out: {}",
                    ins.join(", "),
                    s.outputs.join(", ")
                );
            }
        }
        DagFormat::Dot => {
            println!("digraph springwing {{\n  rankdir=LR;");
            for name in &order {
                let s = project.stage(name)?;
                for i in &s.inputs {
                    match i {
                        Input::Stage { stage, output } => {
                            println!("  \"{stage}\" -> \"{name}\" [label=\"{output}\"];")
                        }
                        Input::Path { path, .. } => println!(
                            "  \"{}\" [shape=note];\n  \"{}\" -> \"{name}\";",
                            path.display(),
                            path.display()
                        ),
                    }
                }
            }
            println!("}}");
        }
        DagFormat::Mermaid => {
            // stage names are valid Mermaid node ids (letters, digits, `_`)
            println!("flowchart LR");
            for name in &order {
                let s = project.stage(name)?;
                for i in &s.inputs {
                    match i {
                        Input::Stage { stage, output } => {
                            println!("  {stage} -->|{output}| {name}")
                        }
                        Input::Path { path, .. } => {
                            println!("  {name}_in[/\"{}\"/] --> {name}", path.display())
                        }
                    }
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
