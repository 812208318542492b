# host/: the bounded file reader, the atomic writer, the decimal integer reader and the
# command-line style every host program uses.
xd_add_test(host_test
  SOURCES file_reader_test.cc atomic_file_test.cc decimal_test.cc cli_test.cc
  LIBS xd_host xd_host_cli LABELS "host;asan")
