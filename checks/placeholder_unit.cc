// Keeps the checks library non-empty while the layer is being filled in.
namespace boundcheck::checks {
int LayerAnchor() { return 0; }
}  // namespace boundcheck::checks
