// A shared library that is not a spinvar plugin: it lacks the factory symbol (test_plugin).
extern "C" int spinvar_test_not_a_plugin() { return 42; }
