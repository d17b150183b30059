fn main() {
    println!("quadform {}", env!("CARGO_PKG_VERSION"));
}
