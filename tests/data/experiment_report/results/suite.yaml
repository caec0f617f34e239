# fixture suite of tests/experiments/report_test.cc (synthetic results)
name: fixture
