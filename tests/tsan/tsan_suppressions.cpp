// ThreadSanitizer suppressions for the TSan phase of scripts/test.sh: third-party
// code only, each with the reason. oneTBB (Debian's libtbb12) is not built with
// TSan, so the synchronisation inside its scheduler (task hand-off and join) is
// invisible and its internal lock-free structures look racy; races are
// suppressed only inside libtbb's own frames ("race:" matches a frame of the
// report's stacks in that library). Races in our code stay reported.
extern "C" __attribute__((used, visibility("default"))) const char* __tsan_default_suppressions() {
  return "race:libtbb.so\n"
         "called_from_lib:libtbb.so\n";
}
