// A plain shared library: one function, no myodem entry point.
extern "C" __attribute__((visibility("default"))) int myodem_test_plain_function(int x) { return 2 * x; }
