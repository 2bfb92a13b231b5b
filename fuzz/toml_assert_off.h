#pragma once
// Force-included into the fuzzer's sources (fuzz/CMakeLists.txt): toml++'s internal
// assertions off, as in the release build (NDEBUG). toml++ 3.3 asserts inside its own
// error path (parse_key on a table header such as "[#a]") just before it reports the
// malformed key, which the release build turns into exit 2 naming the file's line and
// column. The fuzzer tests what users run, so that debug assertion must not abort it.
#define TOML_ASSERT(expr) static_cast<void>(0)
