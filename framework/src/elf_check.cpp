#include "elf_check.h"

#include "ibrflow/fsutil.h"

#include <elf.h>

#include <cstring>
#include <stdexcept>
#include <vector>

namespace ibrflow::detail {
namespace {

#if defined(__x86_64__)
constexpr int kMachine = EM_X86_64;
#elif defined(__aarch64__)
constexpr int kMachine = EM_AARCH64;
#elif defined(__i386__)
constexpr int kMachine = EM_386;
#elif defined(__arm__)
constexpr int kMachine = EM_ARM;
#elif defined(__riscv)
constexpr int kMachine = EM_RISCV;
#elif defined(__powerpc64__)
constexpr int kMachine = EM_PPC64;
#else
constexpr int kMachine = -1;  // unknown host: the machine is not checked
#endif

#if __SIZEOF_POINTER__ == 8
using Ehdr = Elf64_Ehdr;
using Phdr = Elf64_Phdr;
constexpr unsigned char kClass = ELFCLASS64;
#else
using Ehdr = Elf32_Ehdr;
using Phdr = Elf32_Phdr;
constexpr unsigned char kClass = ELFCLASS32;
#endif

#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
constexpr unsigned char kData = ELFDATA2LSB;
#else
constexpr unsigned char kData = ELFDATA2MSB;
#endif

std::string machine_name(int m) {
  switch (m) {
    case EM_X86_64:
      return "x86-64";
    case EM_AARCH64:
      return "AArch64";
    case EM_386:
      return "i386";
    case EM_ARM:
      return "ARM";
    case EM_RISCV:
      return "RISC-V";
    case EM_PPC64:
      return "PowerPC64";
    case EM_PPC:
      return "PowerPC";
    case EM_S390:
      return "s390";
    case EM_MIPS:
      return "MIPS";
    default:
      return "machine " + std::to_string(m);
  }
}

}  // namespace

std::string elf_problem(const std::filesystem::path& file) {
  try {
    // Plugins are a few MB; 1 GiB is a bound, not an expectation. Only the
    // headers are read: the segments need only lie inside the file.
    RegularFile f(file, std::uintmax_t(1) << 30);
    const std::uintmax_t size = f.size();
    unsigned char ident[EI_NIDENT] = {};
    if (f.read_at(0, ident, sizeof ident) < sizeof ident || std::memcmp(ident, ELFMAG, SELFMAG) != 0)
      return "not an ELF shared library";
    if (ident[EI_CLASS] != kClass)
      return std::string("an ELF ") + (ident[EI_CLASS] == ELFCLASS32 ? "32" : "64") + "-bit library; this ibrflow is " +
             (kClass == ELFCLASS32 ? "32" : "64") + "-bit";
    if (ident[EI_DATA] != kData) return "an ELF library of the other byte order";
    Ehdr eh{};
    if (f.read_at(0, &eh, sizeof eh) < sizeof eh)
      return "truncated: " + std::to_string(size) + " bytes, shorter than an ELF header";
    if (kMachine >= 0 && eh.e_machine != kMachine)
      return "built for " + machine_name(eh.e_machine) + "; this ibrflow runs on " + machine_name(kMachine);
    if (eh.e_type != ET_DYN) return "an ELF file that is not a shared library";
    if (eh.e_phentsize != sizeof(Phdr) || eh.e_phnum == 0) return "corrupt ELF header (program header table)";
    std::vector<Phdr> phs(eh.e_phnum);
    const std::size_t ph_bytes = phs.size() * sizeof(Phdr);
    if (f.read_at(eh.e_phoff, phs.data(), ph_bytes) < ph_bytes)
      return "truncated: the program headers end at byte " + std::to_string(std::uintmax_t(eh.e_phoff) + ph_bytes) +
             ", the file has " + std::to_string(size);
    for (std::size_t i = 0; i < phs.size(); ++i) {
      const Phdr& ph = phs[i];
      if (ph.p_type != PT_LOAD && ph.p_type != PT_DYNAMIC) continue;
      const std::uintmax_t end = std::uintmax_t(ph.p_offset) + ph.p_filesz;
      if (end < ph.p_offset || end > size)
        return "truncated: segment " + std::to_string(i) + " ends at byte " + std::to_string(end) + ", the file has " +
               std::to_string(size) + " (an interrupted copy?)";
    }
    return {};
  } catch (const std::runtime_error& e) {
    return e.what();
  }
}

}  // namespace ibrflow::detail
