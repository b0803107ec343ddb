/// Every Rust target the FMUs' libraries are built for, its FMI 2.0 platform
/// folder and its FMI 3.0 platform tuple (read by the build script too).
const FOLDERS: [(&str, &str, &str); 5] = [
    ("x86_64-unknown-linux-gnu", "linux64", "x86_64-linux"),
    (
        "aarch64-unknown-linux-gnu",
        "aarch64-linux",
        "aarch64-linux",
    ),
    ("x86_64-pc-windows-gnu", "win64", "x86_64-windows"),
    ("x86_64-apple-darwin", "darwin64", "x86_64-darwin"),
    ("aarch64-apple-darwin", "darwin64", "aarch64-darwin"),
];
