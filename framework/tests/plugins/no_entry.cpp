// A shared library that is not an ibrflow plugin.
extern "C" __attribute__((visibility("default"))) int some_function() { return 42; }
