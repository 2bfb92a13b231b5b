// Keeps the bounds library non-empty while the layer is being filled in.
namespace boundcheck::bounds {
int LayerAnchor() { return 0; }
}  // namespace boundcheck::bounds
