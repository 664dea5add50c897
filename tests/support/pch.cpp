// The translation unit that builds the test binaries' precompiled header (support/pch.hpp,
// tests/CMakeLists.txt): the binaries reuse it; this file adds nothing of its own.
