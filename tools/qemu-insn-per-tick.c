/*
 * QEMU TCG plugin: guest instructions per fsw tick of the PIL firmware (fsw/firmware).
 *
 * The firmware calls the empty functions `pil_step_begin` and `pil_step_end` around
 * `Fsw::step`. This plugin counts every executed guest instruction (an inline add of
 * each translation block's length when the block starts) and, at each mark, takes the
 * count: `step` = instructions from begin to end (the fsw step, plus the few of the two
 * mark calls), `tick` = from one begin to the next (the whole lockstep period: the
 * semihosting read and write, splitting, decoding, assembling, stepping, encoding).
 * At exit: min / median / p99 / max / mean of both, to the file `out=` or, without it,
 * through qemu_plugin_outs (shown with `-d plugin`). With `raw=FILE`, also every step's
 * count, one a line in execution order (docs/micromath.md splits fsw ticks from the
 * attitude sub-ticks with it).
 *
 * Build (plugin API version 1, QEMU 7.2; only a C compiler is needed, the few API
 * declarations are below):
 *   gcc -O2 -shared -fPIC -o insn-per-tick.so tools/qemu-insn-per-tick.c
 * Use (addresses from `llvm-nm-22 ELF | grep pil_step`):
 *   qemu-system-arm ... -plugin ./insn-per-tick.so,begin=0x...,end=0x...,out=FILE
 */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the subset of QEMU's plugin API (qemu-plugin.h, version 1) used here ---- */
typedef uint64_t qemu_plugin_id_t;
#define QEMU_PLUGIN_EXPORT __attribute__((visibility("default")))
typedef struct qemu_info_t {
    const char *target_name;
    struct {
        int min;
        int cur;
    } version;
    bool system_emulation;
    union {
        struct {
            int smp_vcpus;
            int max_vcpus;
        } system;
    };
} qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *tb, enum qemu_plugin_op op, void *ptr,
                                              uint64_t imm);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *insn, qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void *userdata);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *insn);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);
/* ------------------------------------------------------------------------------ */

QEMU_PLUGIN_EXPORT int qemu_plugin_version = 1;

static uint64_t insns;         /* guest instructions executed (one vCPU) */
static uint64_t begin_addr, end_addr;
static const char *out_path;
static const char *raw_path;
static uint64_t last_begin;
static bool have_begin;

struct series {
    uint64_t *v;
    size_t n, cap;
};
static struct series step, tick;

static void push(struct series *s, uint64_t x)
{
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 1 << 16;
        s->v = realloc(s->v, s->cap * sizeof *s->v);
        if (!s->v) {
            abort();
        }
    }
    s->v[s->n++] = x;
}

static void on_begin(unsigned int vcpu, void *udata)
{
    (void)vcpu;
    (void)udata;
    if (have_begin) {
        push(&tick, insns - last_begin);
    }
    last_begin = insns;
    have_begin = true;
}

static void on_end(unsigned int vcpu, void *udata)
{
    (void)vcpu;
    (void)udata;
    if (have_begin) {
        push(&step, insns - last_begin);
    }
}

static void on_tb(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &insns, n);
    for (size_t i = 0; i < n; i++) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        uint64_t a = qemu_plugin_insn_vaddr(insn);
        if (a == begin_addr) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
        } else if (a == end_addr) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
        }
    }
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

static void describe(char *buf, size_t len, const char *name, struct series *s)
{
    if (s->n == 0) {
        snprintf(buf, len, "%s: no samples\n", name);
        return;
    }
    size_t argmax = 0;
    for (size_t i = 1; i < s->n; i++) {
        if (s->v[i] > s->v[argmax]) {
            argmax = i;
        }
    }
    qsort(s->v, s->n, sizeof *s->v, cmp_u64);
    double sum = 0;
    for (size_t i = 0; i < s->n; i++) {
        sum += (double)s->v[i];
    }
    snprintf(buf, len,
             "%s: n %zu  min %" PRIu64 "  median %" PRIu64 "  p99 %" PRIu64 "  max %" PRIu64
             " (sample %zu, 0-based)  mean %.1f\n",
             name, s->n, s->v[0], s->v[s->n / 2], s->v[(s->n * 99) / 100], s->v[s->n - 1], argmax,
             sum / (double)s->n);
}

static void at_exit(qemu_plugin_id_t id, void *udata)
{
    (void)id;
    (void)udata;
    char a[320], b[320], c[128];
    if (raw_path) {
        /* before describe(), which sorts the series */
        FILE *r = fopen(raw_path, "w");
        if (r) {
            for (size_t i = 0; i < step.n; i++) {
                fprintf(r, "%" PRIu64 "\n", step.v[i]);
            }
            fclose(r);
        }
    }
    describe(a, sizeof a, "instructions per fsw step (Fsw::step)", &step);
    describe(b, sizeof b, "instructions per tick (whole lockstep period)", &tick);
    snprintf(c, sizeof c, "instructions in total: %" PRIu64 "\n", insns);
    FILE *f = out_path ? fopen(out_path, "w") : NULL;
    if (f) {
        fputs(a, f);
        fputs(b, f);
        fputs(c, f);
        fclose(f);
    } else {
        qemu_plugin_outs(a);
        qemu_plugin_outs(b);
        qemu_plugin_outs(c);
    }
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv)
{
    (void)info;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strncmp(a, "begin=", 6) == 0) {
            begin_addr = strtoull(a + 6, NULL, 0) & ~(uint64_t)1; /* Thumb bit */
        } else if (strncmp(a, "end=", 4) == 0) {
            end_addr = strtoull(a + 4, NULL, 0) & ~(uint64_t)1;
        } else if (strncmp(a, "out=", 4) == 0) {
            out_path = a + 4;
        } else if (strncmp(a, "raw=", 4) == 0) {
            raw_path = a + 4;
        } else {
            fprintf(stderr, "insn-per-tick: unknown argument %s\n", a);
            return -1;
        }
    }
    if (!begin_addr || !end_addr) {
        fprintf(stderr, "insn-per-tick: give begin=ADDR,end=ADDR (llvm-nm ELF | grep pil_step)\n");
        return -1;
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_tb);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
