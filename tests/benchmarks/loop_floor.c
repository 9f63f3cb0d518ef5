/* The bench loop's 1 kHz cycle with nothing in it: no Python, no ROS, no model.
 *
 * Two processes share a mapping (three counters and the per-cycle times). The "rig" runs the
 * absolute-deadline loop of bench_nodes/sim_rig_node.py: it sleeps to `margin` before each
 * tick, polls to the tick, checks that the answer to the previous sample is in, and publishes
 * the next sample (a sequence number and a futex wake). The "model" waits on the futex, spins
 * `work` seconds per sample and answers every sample in order. A cycle is on time by the
 * graph's rule: the previous answer in by the tick and the sample out within 0.5 ms of it. What
 * this loop misses, the graph's loop (the same design, the same placement) cannot avoid.
 *
 * Run by loop_floor.py, which compiles it. Usage:
 *   loop_floor SECONDS RIG_CPU MODEL_CPU RIG_PRIO MODEL_PRIO POLL(0|1) MARGIN_S WORK_S
 * prints one JSON line. A priority 1..98 asks for SCHED_FIFO (0: normal). POLL 1 holds
 * /dev/cpu_dma_latency at 0 while it runs (idle CPUs poll), as the graph's `cpu_latency: 0.0`
 * does. A refused CPU, priority or hold is reported in the JSON, not fatal.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <linux/futex.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

typedef struct {
    _Atomic uint32_t sample; /* sequence number + 1 of the last sample out (0: none yet) */
    _Atomic uint32_t answer; /* sequence number + 1 of the last answer */
    _Atomic uint32_t stop;
    _Atomic int32_t model_placed; /* bit 0: pinned, bit 1: priority granted */
} Shared;

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A bounded wait: a stop raised between the model's checks is seen within 50 ms at worst. */
static void futex_wait(_Atomic uint32_t *word, uint32_t value) {
    struct timespec bound = {0, 50 * 1000 * 1000};
    syscall(SYS_futex, word, FUTEX_WAIT, value, &bound, NULL, 0);
}

static void futex_wake(_Atomic uint32_t *word) { syscall(SYS_futex, word, FUTEX_WAKE, 1, NULL, NULL, 0); }

static void sleep_until(double t) {
    struct timespec ts = {(time_t)t, (long)((t - (double)(time_t)t) * 1e9)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

/* Pin to `cpu` and, with a priority, ask for SCHED_FIFO: bit 0 set if pinned, bit 1 if granted. */
static int place(int cpu, int priority) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    int placed = sched_setaffinity(0, sizeof set, &set) == 0;
    struct sched_param param = {priority};
    if (priority == 0 || sched_setscheduler(0, SCHED_FIFO, &param) == 0) placed |= 2;
    return placed;
}

/* Hold /dev/cpu_dma_latency at 0 until exit; 1 if held. Only the device: never create a file. */
static int hold_cpu_latency(void) {
    int fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    struct stat st;
    int32_t zero = 0;
    if (fd < 0) return 0;
    if (fstat(fd, &st) != 0 || !S_ISCHR(st.st_mode) || write(fd, &zero, sizeof zero) != (ssize_t)sizeof zero) {
        close(fd);
        return 0;
    }
    return 1; /* the descriptor stays open: closing it ends the hold */
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static const char *yes(int b) { return b ? "true" : "false"; }

int main(int argc, char **argv) {
    if (argc != 9) {
        fprintf(stderr, "usage: loop_floor SECONDS RIG_CPU MODEL_CPU RIG_PRIO MODEL_PRIO POLL(0|1) MARGIN_S WORK_S\n");
        return 2;
    }
    const double seconds = atof(argv[1]), margin = atof(argv[7]), work = atof(argv[8]);
    const int rig_cpu = atoi(argv[2]), model_cpu = atoi(argv[3]), rig_prio = atoi(argv[4]);
    const int model_prio = atoi(argv[5]), poll = atoi(argv[6]);
    const double dt = 1e-3, tolerance = 5e-4;
    if (!(seconds >= 0.002 && seconds <= 3600.0) || rig_prio < 0 || rig_prio > 98 || model_prio < 0 ||
        model_prio > 98) {
        fprintf(stderr, "loop_floor: SECONDS must be 0.002 .. 3600 and the priorities 0 .. 98\n");
        return 2;
    }
    const long n = (long)(seconds * 1000.0);
    const int polling = poll ? hold_cpu_latency() : 0;
    size_t size = sizeof(Shared) + 2 * (size_t)n * sizeof(double);
    Shared *s = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (s == MAP_FAILED) {
        perror("loop_floor: mmap");
        return 1;
    }
    memset(s, 0, size);
    double *t_pub = (double *)(s + 1), *t_ans = t_pub + n;
    const pid_t parent = getpid();
    pid_t model = fork();
    if (model < 0) {
        perror("loop_floor: fork");
        return 1;
    }
    if (model == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL); /* never outlive the rig */
        if (getppid() != parent) _exit(1);
        atomic_store(&s->model_placed, place(model_cpu, model_prio));
        uint32_t seen = 0;
        while (!atomic_load(&s->stop)) {
            uint32_t v = atomic_load(&s->sample);
            if (v == seen) {
                futex_wait(&s->sample, v);
                continue;
            }
            /* A backlog is answered in order, as the graph's model answers each message. */
            for (uint32_t u = seen + 1; u <= v && !atomic_load(&s->stop); u++) {
                for (double until = now() + work; now() < until;) {
                }
                t_ans[u - 1] = now();
                atomic_store(&s->answer, u);
            }
            seen = v;
        }
        _exit(0);
    }
    const int rig_placed = place(rig_cpu, rig_prio);
    long misses = 0, late_answer = 0, late_publish = 0, groups = 0, run = 0, longest_run = 0;
    double worst_tick = 0.0;
    const double t0 = now() + 0.05;
    for (long k = 0; k < n; k++) {
        const double tick = t0 + (double)k * dt;
        if (tick - margin > now()) sleep_until(tick - margin);
        while (now() < tick) {
        }
        int missed = 0;
        if (k > 0 && atomic_load(&s->answer) < (uint32_t)k) {
            missed = 1;
            late_answer++;
        }
        t_pub[k] = now();
        atomic_store(&s->sample, (uint32_t)(k + 1));
        futex_wake(&s->sample);
        if (t_pub[k] - tick > worst_tick) worst_tick = t_pub[k] - tick;
        if (t_pub[k] - tick > tolerance) {
            missed = 1;
            late_publish++;
        }
        misses += missed;
        if (missed) {
            groups += run == 0;
            run++;
            if (run > longest_run) longest_run = run;
        } else {
            run = 0;
        }
    }
    /* The last answers, however late (a slow model: at most 1 s more); the late ones are the worst. */
    for (const double until = now() + 1.0; atomic_load(&s->answer) < (uint32_t)n && now() < until;) {
        sleep_until(now() + dt);
    }
    atomic_store(&s->stop, 1);
    futex_wake(&s->sample);
    waitpid(model, NULL, 0);
    long answered = 0;
    for (long k = 0; k < n; k++) {
        if (t_ans[k] > 0.0) t_ans[answered++] = t_ans[k] - t_pub[k]; /* in place: answered <= k */
    }
    qsort(t_ans, (size_t)answered, sizeof(double), by_value);
    double p50 = answered ? t_ans[answered / 2] : -1.0, p99 = answered ? t_ans[(answered * 99) / 100] : -1.0;
    double mx = answered ? t_ans[answered - 1] : -1.0;
    const int model_placed = atomic_load(&s->model_placed);
    printf("{\"cycles\": %ld, \"misses\": %ld, \"late_answer\": %ld, \"late_publish\": %ld, \"groups\": %ld, "
           "\"longest_group\": %ld, \"worst_tick_late_ms\": %.3f, \"answered\": %ld, \"p50_ms\": %.4f, "
           "\"p99_ms\": %.4f, \"max_ms\": %.4f, \"rig_pinned\": %s, \"model_pinned\": %s, \"rig_priority\": %s, "
           "\"model_priority\": %s, \"polling\": %s}\n",
           n, misses, late_answer, late_publish, groups, longest_run, 1e3 * worst_tick, answered, 1e3 * p50,
           1e3 * p99, 1e3 * mx, yes(rig_placed & 1), yes(model_placed & 1), yes(rig_placed & 2),
           yes(model_placed & 2), yes(polling));
    return 0;
}
