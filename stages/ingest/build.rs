// Compiles the raw-log protobuf schema with protox (no external protoc):
// generates the prost structs and writes the FileDescriptorSet that every
// MCAP file embeds as its schema.
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=proto/springwing_raw.proto");
    let fds = protox::compile(["springwing_raw.proto"], ["proto"]).expect("compile proto");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR"));
    let bytes = prost::Message::encode_to_vec(&fds);
    std::fs::write(out.join("springwing_raw.fds"), bytes).expect("write descriptor set");
    prost_build::Config::new()
        .compile_fds(fds)
        .expect("generate prost code");
}
