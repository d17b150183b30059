fn main() {
    for (k, v) in quadform_model::Scenario::default().scalar_settings() {
        println!("{k} = {v}");
    }
}
