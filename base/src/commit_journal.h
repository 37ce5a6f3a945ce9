// SPDX-License-Identifier: MIT
// The commit journal of multi-file outputs (atomic_output.cpp). POSIX renames one file at a
// time, so a set of outputs (glTF + .bin, ASF + AMC, an OBJ sequence, EXR + sidecar) is renamed
// under a journal: before the first rename, ".mocap-commit.<pid>.<n>" is written and fsync'ed in
// the first output's directory, listing every (temporary, final) pair and ending with a marker;
// it is removed once the whole set is in place. A process killed between two renames leaves a
// complete journal: the next transaction that writes into that directory finishes the renames
// (every listed temporary still present is moved into place), so the set ends up whole. A torn
// journal (killed while writing it) means no rename had started: its temporaries are removed.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "mocap/base/diagnostics.h"

namespace mocap::detail {

struct RenamePair {
  std::string temp, target;  // absolute paths
};

// Writes and flushes the journal of `pairs` into `directory`; its path, or nullopt (diagnostic).
std::optional<std::string> WriteCommitJournal(const std::string& directory, const std::vector<RenamePair>& pairs,
                                              Diagnostics& diagnostics);

// Once per directory and process: completes the journaled sets of processes that are gone,
// removes their torn journals, and removes the temporaries that such processes left behind
// (".<name>.mocap-tmp.<pid>.<n>" of a pid that no longer runs). What it did is a note.
void RecoverInterruptedCommits(const std::string& directory, Diagnostics& diagnostics);

// Test hook: with MOCAP_TEST_COMMIT_CRASH=K in the environment (or SetCommitCrash), a journaled
// commit ends the process with _exit(137) right after its K-th rename, as a SIGKILL there would.
int CommitCrashAfter();

}  // namespace mocap::detail
