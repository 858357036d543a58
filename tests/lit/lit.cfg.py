# lit configuration for morphpack's golden tests (tests/lit/<tool>/<feature>.test).
import os

import lit.formats

site = lit_config.params.get("site")
if not site:
    lit_config.fatal("run lit through ctest (it passes --param site=<build>/tests/lit.site.cfg.py)")
lit_config.load_config(config, site)

config.name = "morphpack"
config.test_format = lit.formats.ShTest(execute_external=False)
config.suffixes = [".test"]
config.excludes = ["Inputs"]
config.test_source_root = os.path.dirname(__file__)
config.test_exec_root = os.path.join(config.morphpack_build_dir, "tests", "lit-out")

path = os.pathsep.join([config.morphpack_bin_dir, config.llvm_tools_dir, config.environment.get("PATH", os.environ.get("PATH", ""))])
config.environment["PATH"] = path
config.environment["LC_ALL"] = "C"
for var in ("HOME", "TMPDIR", "ASAN_OPTIONS", "UBSAN_OPTIONS"):
    if var in os.environ:
        config.environment[var] = os.environ[var]

src = config.morphpack_src_dir
corpus = os.path.normpath(os.path.join(src, "..", "shared", "corpus"))
config.substitutions.append(("%data", os.path.join(src, "testdata")))
config.substitutions.append(("%corpus", corpus))
config.substitutions.append(("%scripts", os.path.join(src, "scripts")))
config.substitutions.append(("%expect-exit", os.path.join(config.test_source_root, "expect-exit")))
config.substitutions.append(("%on-terminal", "python3 " + os.path.join(config.test_source_root, "on-terminal")))
config.substitutions.append(("%bin", config.morphpack_bin_dir))

if os.path.isdir(corpus):
    config.available_features.add("corpus")
else:
    lit_config.warning("SKIPPING corpus tests: %s is absent (clone beside ../shared to run them)" % corpus)

# Tools built with AddressSanitizer (MORPHPACK_SANITIZE): a test of running out of memory
# cannot run there, since the sanitizer ends the process on a failed allocation instead of
# letting operator new throw.
with open(os.path.join(config.morphpack_bin_dir, "morph-dump"), "rb") as f:
    if b"__asan_init" in f.read():
        config.available_features.add("asan")
