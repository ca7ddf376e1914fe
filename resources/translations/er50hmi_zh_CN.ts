<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="zh_CN">
    <context>
        <name>BackupBox</name>
        <message>
            <source>a backup or restore is running</source>
            <translation>正在进行备份或恢复</translation>
        </message>
        <message>
            <source>not while the robot moves: the cell's files may change</source>
            <translation>机器人运动时不可操作：工作站文件可能会变化</translation>
        </message>
        <message>
            <source>not while a program runs: stop it first</source>
            <translation>程序运行时不可操作：请先停止程序</translation>
        </message>
        <message>
            <source>Write the cell folder {0} and the programs in {1} to one archive</source>
            <translation>将工作站文件夹 {0} 和 {1} 中的程序写入一个归档文件</translation>
        </message>
        <message>
            <source>Replace the cell folder's files and the programs by an archive's (the state before is kept as a pre-restore archive next to the cell folder)</source>
            <translation>用归档文件中的内容替换工作站文件夹的文件和程序（之前的状态保存为工作站文件夹旁的恢复前归档）</translation>
        </message>
        <message>
            <source>Backup</source>
            <translation>备份</translation>
        </message>
        <message>
            <source>Back up…</source>
            <translation>备份…</translation>
        </message>
        <message>
            <source>Restore…</source>
            <translation>恢复…</translation>
        </message>
        <message>
            <source>Back up the cell</source>
            <translation>备份工作站</translation>
        </message>
        <message>
            <source>Restore the cell</source>
            <translation>恢复工作站</translation>
        </message>
        <message>
            <source>Restore</source>
            <translation>恢复</translation>
        </message>
        <message>
            <source>Replace the files of the cell folder {0} and the programs in {1} by those of {2}?
The state now is kept as a pre-restore archive next to the cell folder. Save your open programs first: a restore changes them on disk.</source>
            <translation>用 {2} 中的内容替换工作站文件夹 {0} 的文件和 {1} 中的程序？
当前状态将保存为工作站文件夹旁的恢复前归档。请先保存打开的程序：恢复会改变磁盘上的程序。</translation>
        </message>
        <message>
            <source>Backing up to {0}…</source>
            <translation>正在备份到 {0}…</translation>
        </message>
        <message>
            <source>Restoring {0}…</source>
            <translation>正在恢复 {0}…</translation>
        </message>
        <message>
            <source>Backed up {0} files to {1}.</source>
            <translation>已将 {0} 个文件备份到 {1}。</translation>
        </message>
        <message>
            <source>Restored {0}.</source>
            <translation>已恢复 {0}。</translation>
        </message>
        <message>
            <source>changed</source>
            <translation>已更改</translation>
        </message>
        <message>
            <source>added</source>
            <translation>已添加</translation>
        </message>
        <message>
            <source>removed</source>
            <translation>已删除</translation>
        </message>
        <message>
            <source>No file changed: the folders already hold that backup.</source>
            <translation>没有文件变化：文件夹中已是该备份的内容。</translation>
        </message>
        <message>
            <source>The state before is kept in {0}.</source>
            <translation>之前的状态保存在 {0}。</translation>
        </message>
        <message>
            <source>Restart er50hmi to apply them: the files are read when it starts.</source>
            <translation>重启 er50hmi 以生效：文件在启动时读取。</translation>
        </message>
    </context>
    <context>
        <name>Banner</name>
        <message>
            <source>Reconnect</source>
            <translation>重新连接</translation>
        </message>
        <message>
            <source>Connecting to the motion controller… Motion controls are disabled until it is up.</source>
            <translation>正在连接运动控制器… 连接成功前，运动控制不可用。</translation>
        </message>
        <message>
            <source>Controller not responding: no new status from the motion process. Motion controls are disabled; the emergency stop is still sent. If this lasts more than a few seconds, press the emergency stop and check the cell PC.</source>
            <translation>控制器无响应：运动进程没有新的状态。运动控制已禁用；急停仍会发送。若持续数秒以上，请按下急停并检查工作站电脑。</translation>
        </message>
        <message>
            <source>Controller lost: the motion process ended ({0}). Motion has stopped. Press Reconnect to start it again; the robot will not move until you power on.</source>
            <translation>控制器丢失：运动进程已结束（{0}）。运动已停止。按“重新连接”重新启动；上电之前机器人不会运动。</translation>
        </message>
        <message>
            <source>No motion controller: {0}. Check the robot file and cell settings, then press Reconnect.</source>
            <translation>没有运动控制器：{0}。请检查机器人文件和工作站设置，然后按“重新连接”。</translation>
        </message>
    </context>
    <context>
        <name>BusBox</name>
        <message>
            <source>Drive bus</source>
            <translation>驱动总线</translation>
        </message>
        <message>
            <source>Simulated cell (sim)</source>
            <translation>仿真工作站 (sim)</translation>
        </message>
        <message>
            <source>EtherCAT through pysoem (soem)</source>
            <translation>EtherCAT（pysoem，soem）</translation>
        </message>
        <message>
            <source>Interface</source>
            <translation>网口</translation>
        </message>
        <message>
            <source>e.g. eth1</source>
            <translation>例如 eth1</translation>
        </message>
        <message>
            <source>Use from the next start</source>
            <translation>下次启动时使用</translation>
        </message>
        <message>
            <source>Now: {0}.</source>
            <translation>当前：{0}。</translation>
        </message>
        <message>
            <source>the simulated cell</source>
            <translation>仿真工作站</translation>
        </message>
        <message>
            <source>EtherCAT on {0}</source>
            <translation>EtherCAT（网口 {0}）</translation>
        </message>
        <message>
            <source>Chosen on the command line (--bus); start er50hmi without --bus to choose it here.</source>
            <translation>已在命令行中指定（--bus）；不带 --bus 启动 er50hmi 即可在此选择。</translation>
        </message>
        <message>
            <source>The drive bus the motion controller uses</source>
            <translation>运动控制器使用的驱动总线</translation>
        </message>
        <message>
            <source>Saved in the cell folder's {0}; applies at the next start. EtherCAT needs the privileges for raw sockets (root, or CAP_NET_RAW and CAP_NET_ADMIN: docs/fieldbus.md, Commissioning).</source>
            <translation>保存在工作站文件夹的 {0} 中，下次启动时生效。EtherCAT 需要原始套接字权限（root，或 CAP_NET_RAW 和 CAP_NET_ADMIN：见 docs/fieldbus.md 调试一节）。</translation>
        </message>
        <message>
            <source>{0}: fix the file first</source>
            <translation>{0}：请先修正该文件</translation>
        </message>
        <message>
            <source>cannot save: {0}</source>
            <translation>无法保存：{0}</translation>
        </message>
        <message>
            <source>Saved {0}: {1} from the next start.</source>
            <translation>已保存 {0}：下次启动起使用 {1}。</translation>
        </message>
    </context>
    <context>
        <name>CartesianJogPage</name>
        <message>
            <source>Jog (Cartesian)</source>
            <translation>笛卡尔点动</translation>
        </message>
        <message>
            <source>TCP</source>
            <translation>TCP</translation>
        </message>
        <message>
            <source>Frame</source>
            <translation>坐标系</translation>
        </message>
        <message>
            <source>The frame whose axes the Cartesian jog follows</source>
            <translation>笛卡尔点动所沿的坐标系</translation>
        </message>
        <message>
            <source>Go to Jog (joint)</source>
            <translation>转到关节点动</translation>
        </message>
        <message>
            <source>Open the joint jog page (the way out named here)</source>
            <translation>打开关节点动页面（按此处提示解除）</translation>
        </message>
        <message>
            <source>In base</source>
            <translation>基坐标系下</translation>
        </message>
        <message>
            <source>The TCP orientation as Euler angles a, b, c ({0}, as in the robot file)</source>
            <translation>TCP 姿态的欧拉角 a、b、c（{0}，与机器人文件一致）</translation>
        </message>
        <message>
            <source>Keyboard jog: {0} (hold the key)</source>
            <translation>键盘点动：{0}（按住按键）</translation>
        </message>
        <message>
            <source>Last jog: {0}</source>
            <translation>上次点动：{0}</translation>
        </message>
        <message>
            <source>base</source>
            <translation>基坐标系</translation>
        </message>
        <message>
            <source>tool</source>
            <translation>工具坐标系</translation>
        </message>
        <message>
            <source>key released</source>
            <translation>按键已松开</translation>
        </message>
        <message>
            <source>focus left the page (other window, dialog, page change)</source>
            <translation>焦点离开了本页（其他窗口、对话框或切换页面）</translation>
        </message>
        <message>
            <source>the page was left</source>
            <translation>已离开本页</translation>
        </message>
        <message>
            <source>In {0} (jog frame)</source>
            <translation>{0}下（点动坐标系）</translation>
        </message>
        <message>
            <source>The TCP is the origin of the tool frame; the jog follows the tool's axes shown above</source>
            <translation>TCP 是工具坐标系的原点；点动沿上方显示的工具坐标轴进行</translation>
        </message>
        <message>
            <source>Jog axes in base:</source>
            <translation>点动轴（基坐标系）：</translation>
        </message>
        <message>
            <source>Press and hold to finish the paused step</source>
            <translation>按住以完成已暂停的单步</translation>
        </message>
        <message>
            <source>turn about {0} of {1} through the TCP</source>
            <translation>绕 {1} 的 {0} 轴经 TCP 旋转</translation>
        </message>
        <message>
            <source>move along {0} of {1}</source>
            <translation>沿 {1} 的 {0} 轴移动</translation>
        </message>
        <message>
            <source>Hold to {0}; release stops</source>
            <translation>按住以{0}；松开即停</translation>
        </message>
        <message>
            <source>deg</source>
            <translation>度</translation>
        </message>
        <message>
            <source>mm</source>
            <translation>mm</translation>
        </message>
        <message>
            <source>Hold to {0} by {1} {2}; release stops</source>
            <translation>按住以{0} {1} {2}；松开即停</translation>
        </message>
        <message>
            <source>AUTOMATIC: jog is refused ({0})</source>
            <translation>自动模式：不允许点动（{0}）</translation>
        </message>
        <message>
            <source>Jog locked: {0}</source>
            <translation>点动已锁定：{0}</translation>
        </message>
    </context>
    <context>
        <name>CodeEditor</name>
        <message>
            <source>Breakpoint on a line without a statement: it never stops the program</source>
            <translation>断点所在行没有语句：程序不会在此停止</translation>
        </message>
        <message>
            <source>Breakpoint (click to remove)</source>
            <translation>断点（单击删除）</translation>
        </message>
        <message>
            <source>Click to set a breakpoint</source>
            <translation>单击设置断点</translation>
        </message>
    </context>
    <context>
        <name>EndCause</name>
        <message>
            <source>released</source>
            <translation>已松开</translation>
        </message>
        <message>
            <source>the pointer left the button</source>
            <translation>指针离开了按钮</translation>
        </message>
        <message>
            <source>the window lost focus</source>
            <translation>窗口失去焦点</translation>
        </message>
        <message>
            <source>the button lost the keyboard focus</source>
            <translation>按钮失去了键盘焦点</translation>
        </message>
        <message>
            <source>the button was hidden</source>
            <translation>按钮被隐藏</translation>
        </message>
        <message>
            <source>the button was disabled</source>
            <translation>按钮被禁用</translation>
        </message>
        <message>
            <source>the touch was cancelled</source>
            <translation>触摸被取消</translation>
        </message>
    </context>
    <context>
        <name>EventModel</name>
        <message>
            <source>{0} rejected: {1}</source>
            <translation>{0} 被拒绝：{1}</translation>
        </message>
        <message>
            <source>{0} failed: {1}</source>
            <translation>{0} 失败：{1}</translation>
        </message>
        <message>
            <source>Info</source>
            <translation>信息</translation>
        </message>
        <message>
            <source>Warning</source>
            <translation>警告</translation>
        </message>
        <message>
            <source>Error</source>
            <translation>错误</translation>
        </message>
        <message>
            <source>Time</source>
            <translation>时间</translation>
        </message>
        <message>
            <source>Severity</source>
            <translation>级别</translation>
        </message>
        <message>
            <source>Code</source>
            <translation>代码</translation>
        </message>
        <message>
            <source>Text</source>
            <translation>内容</translation>
        </message>
    </context>
    <context>
        <name>EventsPage</name>
        <message>
            <source>Events</source>
            <translation>事件</translation>
        </message>
        <message>
            <source>Show:</source>
            <translation>显示：</translation>
        </message>
        <message>
            <source>Info</source>
            <translation>信息</translation>
        </message>
        <message>
            <source>Warning</source>
            <translation>警告</translation>
        </message>
        <message>
            <source>Error</source>
            <translation>错误</translation>
        </message>
        <message>
            <source>Filter by text or code…</source>
            <translation>按内容或代码筛选…</translation>
        </message>
        <message>
            <source>Copy</source>
            <translation>复制</translation>
        </message>
        <message>
            <source>Copy the selected events (or all shown) as text</source>
            <translation>以文本复制所选事件（未选择时复制全部显示的事件）</translation>
        </message>
        <message>
            <source>Export CSV…</source>
            <translation>导出 CSV…</translation>
        </message>
        <message>
            <source>Save the events shown to a CSV file</source>
            <translation>将显示的事件保存为 CSV 文件</translation>
        </message>
        <message>
            <source>Clear view</source>
            <translation>清空列表</translation>
        </message>
        <message>
            <source>Empty this list; the log keeps every event and new ones still appear</source>
            <translation>清空此列表；日志仍保留所有事件，新事件照常显示</translation>
        </message>
        <message>
            <source>{0} of {1} shown</source>
            <translation>显示 {0} / {1} 条</translation>
        </message>
        <message>
            <source>{0} events copied</source>
            <translation>已复制 {0} 条事件</translation>
        </message>
        <message>
            <source>Export events</source>
            <translation>导出事件</translation>
        </message>
        <message>
            <source>CSV files (*.csv)</source>
            <translation>CSV 文件 (*.csv)</translation>
        </message>
        <message>
            <source>Exporting…</source>
            <translation>正在导出…</translation>
        </message>
        <message>
            <source>{0} events exported to {1}</source>
            <translation>已导出 {0} 条事件到 {1}</translation>
        </message>
        <message>
            <source>Export failed: {0}</source>
            <translation>导出失败：{0}</translation>
        </message>
        <message>
            <source>View cleared at {0}; new events still appear</source>
            <translation>列表已于 {0} 清空；新事件照常显示</translation>
        </message>
    </context>
    <context>
        <name>FindBar</name>
        <message>
            <source>Find:</source>
            <translation>查找：</translation>
        </message>
        <message>
            <source>Previous</source>
            <translation>上一个</translation>
        </message>
        <message>
            <source>Next</source>
            <translation>下一个</translation>
        </message>
        <message>
            <source>Match case</source>
            <translation>区分大小写</translation>
        </message>
        <message>
            <source>Close (Esc)</source>
            <translation>关闭 (Esc)</translation>
        </message>
        <message>
            <source>not found</source>
            <translation>未找到</translation>
        </message>
    </context>
    <context>
        <name>FramesPage</name>
        <message>
            <source>Frames</source>
            <translation>坐标系</translation>
        </message>
        <message>
            <source>Active</source>
            <translation>当前</translation>
        </message>
        <message>
            <source>Tool</source>
            <translation>工具</translation>
        </message>
        <message>
            <source>Frame</source>
            <translation>坐标系</translation>
        </message>
        <message>
            <source>Select tool</source>
            <translation>选用工具</translation>
        </message>
        <message>
            <source>Select frame</source>
            <translation>选用坐标系</translation>
        </message>
        <message>
            <source>Tools</source>
            <translation>工具</translation>
        </message>
        <message>
            <source>Calibrate tool (4 points)</source>
            <translation>标定工具（4 点法）</translation>
        </message>
        <message>
            <source>User frames</source>
            <translation>用户坐标系</translation>
        </message>
        <message>
            <source>Calibrate frame (3 points)</source>
            <translation>标定坐标系（3 点法）</translation>
        </message>
        <message>
            <source>Name</source>
            <translation>名称</translation>
        </message>
        <message>
            <source>Where</source>
            <translation>来源</translation>
        </message>
        <message>
            <source>Enter a tool: the TCP in the flange frame</source>
            <translation>输入工具：法兰坐标系下的 TCP</translation>
        </message>
        <message>
            <source>Define tool</source>
            <translation>定义工具</translation>
        </message>
        <message>
            <source>Delete tool</source>
            <translation>删除工具</translation>
        </message>
        <message>
            <source>Enter a user frame: its pose in the base frame</source>
            <translation>输入用户坐标系：其在基坐标系下的位姿</translation>
        </message>
        <message>
            <source>Define user frame</source>
            <translation>定义用户坐标系</translation>
        </message>
        <message>
            <source>Delete user frame</source>
            <translation>删除用户坐标系</translation>
        </message>
        <message>
            <source>The cell folder's frames have problems: {0}</source>
            <translation>工作站文件夹中的坐标系有问题：{0}</translation>
        </message>
        <message>
            <source>robot file</source>
            <translation>机器人文件</translation>
        </message>
        <message>
            <source>cell folder</source>
            <translation>工作站文件夹</translation>
        </message>
        <message>
            <source>cell folder (not in the controller)</source>
            <translation>工作站文件夹（不在控制器中）</translation>
        </message>
        <message>
            <source>cell folder (the controller has another pose)</source>
            <translation>工作站文件夹（控制器中的位姿不同）</translation>
        </message>
        <message>
            <source>controller only (not saved)</source>
            <translation>仅在控制器中（未保存）</translation>
        </message>
        <message>
            <source>Now: tool {0}, frame {1}</source>
            <translation>当前：工具 {0}，坐标系 {1}</translation>
        </message>
        <message>
            <source>a change is being saved</source>
            <translation>正在保存更改</translation>
        </message>
        <message>
            <source>Save in the cell folder and apply to the controller</source>
            <translation>保存到工作站文件夹并应用到控制器</translation>
        </message>
        <message>
            <source>select one in the table first</source>
            <translation>请先在表格中选择一项</translation>
        </message>
        <message>
            <source>the robot file's tool cannot be deleted</source>
            <translation>不能删除机器人文件中的工具</translation>
        </message>
        <message>
            <source>Delete from the cell folder and the controller</source>
            <translation>从工作站文件夹和控制器中删除</translation>
        </message>
        <message>
            <source>{0} is the active tool</source>
            <translation>{0} 是当前工具</translation>
        </message>
        <message>
            <source>{0} is the active frame</source>
            <translation>{0} 是当前坐标系</translation>
        </message>
        <message>
            <source>Make it the active tool (saved)</source>
            <translation>设为当前工具（保存）</translation>
        </message>
        <message>
            <source>Make it the active frame (saved)</source>
            <translation>设为当前坐标系（保存）</translation>
        </message>
        <message>
            <source>tool {0} is the robot file's tool: change it in the robot file</source>
            <translation>工具 {0} 来自机器人文件：请在机器人文件中修改</translation>
        </message>
        <message>
            <source>Not saved: {0}</source>
            <translation>未保存：{0}</translation>
        </message>
        <message>
            <source>{0} — saved in the cell folder, but the controller refused it: {1}</source>
            <translation>{0} — 已保存到工作站文件夹，但控制器拒绝了：{1}</translation>
        </message>
        <message>
            <source>Not defined: {0}</source>
            <translation>未定义：{0}</translation>
        </message>
        <message>
            <source>tool</source>
            <translation>工具坐标系</translation>
        </message>
        <message>
            <source>user frame</source>
            <translation>用户坐标系</translation>
        </message>
        <message>
            <source>Saved {0} {1} = {2}</source>
            <translation>已保存{0} {1} = {2}</translation>
        </message>
        <message>
            <source>Not deleted: {0}</source>
            <translation>未删除：{0}</translation>
        </message>
        <message>
            <source>Delete {0} from the cell folder and the controller?</source>
            <translation>从工作站文件夹和控制器中删除 {0} 吗？</translation>
        </message>
        <message>
            <source>Deleted {0}</source>
            <translation>已删除 {0}</translation>
        </message>
        <message>
            <source>Not selected: {0}</source>
            <translation>未选用：{0}</translation>
        </message>
        <message>
            <source>Active tool: {0}</source>
            <translation>当前工具：{0}</translation>
        </message>
        <message>
            <source>Active frame: {0}</source>
            <translation>当前坐标系：{0}</translation>
        </message>
        <message>
            <source>Delete</source>
            <translation>删除</translation>
        </message>
    </context>
    <context>
        <name>Header</name>
        <message>
            <source>Mode</source>
            <translation>模式</translation>
        </message>
        <message>
            <source>Speed</source>
            <translation>速度</translation>
        </message>
        <message>
            <source>Slow</source>
            <translation>低速</translation>
        </message>
        <message>
            <source>Middle</source>
            <translation>中速</translation>
        </message>
        <message>
            <source>High</source>
            <translation>高速</translation>
        </message>
        <message>
            <source>MANUAL</source>
            <translation>手动</translation>
        </message>
        <message>
            <source>AUTOMATIC</source>
            <translation>自动</translation>
        </message>
        <message>
            <source>No alarms</source>
            <translation>无报警</translation>
        </message>
        <message>
            <source>simulated cell</source>
            <translation>仿真工作站</translation>
        </message>
        <message>
            <source>EtherCAT</source>
            <translation>EtherCAT</translation>
        </message>
        <message>
            <source>connecting…</source>
            <translation>正在连接…</translation>
        </message>
        <message>
            <source>connected</source>
            <translation>已连接</translation>
        </message>
        <message>
            <source>not responding</source>
            <translation>无响应</translation>
        </message>
        <message>
            <source>controller lost</source>
            <translation>控制器丢失</translation>
        </message>
        <message>
            <source>no controller</source>
            <translation>无控制器</translation>
        </message>
        <message>
            <source>closed</source>
            <translation>已关闭</translation>
        </message>
        <message>
            <source>Power on</source>
            <translation>已上电</translation>
        </message>
        <message>
            <source>Power off</source>
            <translation>已下电</translation>
        </message>
        <message>
            <source>Disabled</source>
            <translation>未使能</translation>
        </message>
        <message>
            <source>Standby</source>
            <translation>待机</translation>
        </message>
        <message>
            <source>Moving</source>
            <translation>运动中</translation>
        </message>
        <message>
            <source>Homing</source>
            <translation>回原点</translation>
        </message>
        <message>
            <source>Stopping</source>
            <translation>停止中</translation>
        </message>
        <message>
            <source>Error stop</source>
            <translation>错误停止</translation>
        </message>
        <message>
            <source>Group state (PLCopen {0})</source>
            <translation>机器人组状态（PLCopen {0}）</translation>
        </message>
        <message>
            <source>E-STOP</source>
            <translation>急停</translation>
        </message>
        <message>
            <source>paused</source>
            <translation>已暂停</translation>
        </message>
        <message>
            <source>Operating mode: MANUAL (250 mm/s, hold-to-run) or AUTOMATIC</source>
            <translation>操作模式：手动（250 mm/s，按住运行）或自动</translation>
        </message>
        <message>
            <source>Override {0:.0f} %</source>
            <translation>倍率 {0:.0f} %</translation>
        </message>
        <message>
            <source>Tool {0} · Frame {1}</source>
            <translation>工具 {0} · 坐标系 {1}</translation>
        </message>
        <message>
            <source>Cycle {0:.1f} ms · p99 {1:.0f} µs · overruns {2}</source>
            <translation>周期 {0:.1f} ms · p99 {1:.0f} µs · 超时 {2} 次</translation>
        </message>
        <message>
            <source>E-stop chain closed</source>
            <translation>急停回路闭合</translation>
        </message>
        <message>
            <source>E-stop chain OPEN</source>
            <translation>急停回路断开</translation>
        </message>
        <message>
            <source>released</source>
            <translation>松开</translation>
        </message>
        <message>
            <source>middle</source>
            <translation>中间位</translation>
        </message>
        <message>
            <source>panic</source>
            <translation>紧急位</translation>
        </message>
        <message>
            <source>discrepancy</source>
            <translation>不一致</translation>
        </message>
        <message>
            <source>Enabling {0}</source>
            <translation>使能开关 {0}</translation>
        </message>
        <message>
            <source>Key {0}</source>
            <translation>钥匙 {0}</translation>
        </message>
        <message>
            <source>The hardwired safety inputs as the controller reads them. Software is not a safety function: the cell's safety controller and the drives' STO are.</source>
            <translation>控制器读取到的硬接线安全输入。软件不是安全功能：安全功能由工作站的安全控制器和驱动器的 STO 实现。</translation>
        </message>
    </context>
    <context>
        <name>IoPage</name>
        <message>
            <source>I/O</source>
            <translation>输入/输出</translation>
        </message>
        <message>
            <source>Digital inputs</source>
            <translation>数字输入</translation>
        </message>
        <message>
            <source>Digital outputs</source>
            <translation>数字输出</translation>
        </message>
        <message>
            <source>Outputs can be forced in MANUAL; in AUTOMATIC the program sets them (SetDO). Programs wait for inputs with WaitDI.</source>
            <translation>手动模式下可强制输出；自动模式下由程序设置输出（SetDO）。程序用 WaitDI 等待输入。</translation>
        </message>
        <message>
            <source>Simulated cell: switch an input as its sensor would.</source>
            <translation>仿真工作站：可像传感器一样切换输入。</translation>
        </message>
        <message>
            <source>E-stop chain</source>
            <translation>急停回路</translation>
        </message>
        <message>
            <source>enabling device</source>
            <translation>使能开关</translation>
        </message>
        <message>
            <source>enabling device, panic</source>
            <translation>使能开关（紧急位）</translation>
        </message>
        <message>
            <source>mode key switch</source>
            <translation>模式钥匙开关</translation>
        </message>
        <message>
            <source>safety: {0}</source>
            <translation>安全：{0}</translation>
        </message>
        <message>
            <source>on</source>
            <translation>开</translation>
        </message>
        <message>
            <source>off</source>
            <translation>关</translation>
        </message>
        <message>
            <source>Set off</source>
            <translation>置为关</translation>
        </message>
        <message>
            <source>Set on</source>
            <translation>置为开</translation>
        </message>
        <message>
            <source>Switch off</source>
            <translation>关闭</translation>
        </message>
        <message>
            <source>Switch on</source>
            <translation>打开</translation>
        </message>
    </context>
    <context>
        <name>JogSession</name>
        <message>
            <source>No jog yet.</source>
            <translation>尚未点动。</translation>
        </message>
        <message>
            <source>another jog control was pressed</source>
            <translation>按下了另一个点动按钮</translation>
        </message>
        <message>
            <source>{0}: finishing the step (hold)…</source>
            <translation>{0}：正在完成本步（请按住）…</translation>
        </message>
        <message>
            <source>{0}: one step (hold until it is done)…</source>
            <translation>{0}：单步（按住直到完成）…</translation>
        </message>
        <message>
            <source>{0}: jogging (hold)…</source>
            <translation>{0}：点动中（请按住）…</translation>
        </message>
        <message>
            <source>released</source>
            <translation>已松开</translation>
        </message>
        <message>
            <source>{0}: stopping — {1}</source>
            <translation>{0}：正在停止 — {1}</translation>
        </message>
        <message>
            <source>{0} refused: {1}</source>
            <translation>{0} 被拒绝：{1}</translation>
        </message>
        <message>
            <source>{0} stopped: {1}</source>
            <translation>{0} 已停止：{1}</translation>
        </message>
        <message>
            <source>{0} stopped: emergency stop</source>
            <translation>{0} 已停止：急停</translation>
        </message>
        <message>
            <source>{0} stopped: the hold-to-run lease lapsed (the window did not respond in time); release and press again</source>
            <translation>{0} 已停止：按住运行授权已失效（窗口未及时响应）；请松开后重新按下</translation>
        </message>
        <message>
            <source>{0}: step done</source>
            <translation>{0}：本步完成</translation>
        </message>
        <message>
            <source>{0}: step paused — the hold-to-run lease lapsed (the window did not respond in time); release and press {0} again to finish it</source>
            <translation>{0}：单步已暂停 — 按住运行授权已失效（窗口未及时响应）；请松开后再次按 {0} 完成</translation>
        </message>
        <message>
            <source>{0} stopped: error stop ({1})</source>
            <translation>{0} 已停止：错误停止（{1}）</translation>
        </message>
        <message>
            <source>{0}: step paused on its way ({1}); press {0} again to finish it, or Stop</source>
            <translation>{0}：单步在途中暂停（{1}）；再次按 {0} 完成，或按“停止”</translation>
        </message>
        <message>
            <source>the lease lapsed</source>
            <translation>授权已失效</translation>
        </message>
        <message>
            <source>{0} stopped: the motion controller is gone</source>
            <translation>{0} 已停止：运动控制器已断开</translation>
        </message>
    </context>
    <context>
        <name>JointJogPage</name>
        <message>
            <source>Jog (joint)</source>
            <translation>关节点动</translation>
        </message>
        <message>
            <source>Joints</source>
            <translation>关节</translation>
        </message>
        <message>
            <source>Position in range (deg)</source>
            <translation>行程内位置（度）</translation>
        </message>
        <message>
            <source>Actual</source>
            <translation>实际</translation>
        </message>
        <message>
            <source>Commanded</source>
            <translation>指令</translation>
        </message>
        <message>
            <source>State</source>
            <translation>状态</translation>
        </message>
        <message>
            <source>Keyboard jog: {0} (hold the key)</source>
            <translation>键盘点动：{0}（按住按键）</translation>
        </message>
        <message>
            <source>Last jog: {0}</source>
            <translation>上次点动：{0}</translation>
        </message>
        <message>
            <source>key released</source>
            <translation>按键已松开</translation>
        </message>
        <message>
            <source>focus left the page (other window, dialog, page change)</source>
            <translation>焦点离开了本页（其他窗口、对话框或切换页面）</translation>
        </message>
        <message>
            <source>the page was left</source>
            <translation>已离开本页</translation>
        </message>
        <message>
            <source>J{0}: range {1:g} … {2:g} deg</source>
            <translation>J{0}：行程 {1:g} … {2:g} 度</translation>
        </message>
        <message>
            <source>J{0} PLCopen state: {1}</source>
            <translation>J{0} PLCopen 状态：{1}</translation>
        </message>
        <message>
            <source>Press and hold to finish the paused step</source>
            <translation>按住以完成已暂停的单步</translation>
        </message>
        <message>
            <source>Disabled</source>
            <translation>未使能</translation>
        </message>
        <message>
            <source>Standstill</source>
            <translation>静止</translation>
        </message>
        <message>
            <source>Homing</source>
            <translation>回原点</translation>
        </message>
        <message>
            <source>Discrete</source>
            <translation>离散运动</translation>
        </message>
        <message>
            <source>Continuous</source>
            <translation>连续</translation>
        </message>
        <message>
            <source>Stopping</source>
            <translation>停止中</translation>
        </message>
        <message>
            <source>Error</source>
            <translation>错误</translation>
        </message>
        <message>
            <source>Hold to jog J{0} {1}; release stops</source>
            <translation>按住点动 J{0} {1}；松开即停</translation>
        </message>
        <message>
            <source>Hold to move J{0} by {1}{2} deg; release stops</source>
            <translation>按住使 J{0} 移动 {1}{2} 度；松开即停</translation>
        </message>
        <message>
            <source>AUTOMATIC: jog is refused ({0})</source>
            <translation>自动模式：不允许点动（{0}）</translation>
        </message>
        <message>
            <source>Jog locked: {0}</source>
            <translation>点动已锁定：{0}</translation>
        </message>
    </context>
    <context>
        <name>KeyCaptureEdit</name>
        <message>
            <source>Press a key…</source>
            <translation>请按键…</translation>
        </message>
    </context>
    <context>
        <name>MainWindow</name>
        <message>
            <source>er50hmi — EFORT ER50</source>
            <translation>er50hmi — 埃夫特 ER50</translation>
        </message>
        <message>
            <source>3D view</source>
            <translation>三维视图</translation>
        </message>
        <message>
            <source>Plots</source>
            <translation>曲线</translation>
        </message>
        <message>
            <source>Close er50hmi</source>
            <translation>关闭 er50hmi</translation>
        </message>
        <message>
            <source>The robot is moving. Stop it, switch the drives off and close?</source>
            <translation>机器人正在运动。停止运动、驱动器下电并关闭吗？</translation>
        </message>
    </context>
    <context>
        <name>MasteringBox</name>
        <message>
            <source>Mastering</source>
            <translation>零点标定</translation>
        </message>
        <message>
            <source>Bring every joint to its mechanical zero mark (jog slowly), then record: the drives' counts there become the offsets that make the joints zero. Allowed powered off or at standstill. The bus reads the offsets when it starts: reconnect after mastering.</source>
            <translation>将每个关节移到其机械零点标记处（慢速点动），然后记录：驱动器在该处的计数值成为使关节为零的偏移量。仅在下电或静止时允许。总线在启动时读取偏移量：标定后请重新连接。</translation>
        </message>
        <message>
            <source>Record offsets at the zero marks…</source>
            <translation>在零点标记处记录偏移量…</translation>
        </message>
        <message>
            <source>Offsets now (counts): {0}</source>
            <translation>当前偏移量（计数）：{0}</translation>
        </message>
        <message>
            <source>Is every joint at its mechanical zero mark? The joints read now:
{0}
Their offsets are replaced (the old file is kept as {1}.bak).</source>
            <translation>每个关节都在其机械零点标记处吗？当前关节读数：
{0}
其偏移量将被替换（旧文件保存为 {1}.bak）。</translation>
        </message>
        <message>
            <source>mastering is for an EtherCAT cell</source>
            <translation>零点标定仅适用于 EtherCAT 工作站</translation>
        </message>
        <message>
            <source>Reconnect (or restart er50hmi) for the bus to use them.</source>
            <translation>请重新连接（或重启 er50hmi），总线才会使用新的偏移量。</translation>
        </message>
    </context>
    <context>
        <name>PlotsPanel</name>
        <message>
            <source>Export plots as CSV</source>
            <translation>将曲线导出为 CSV</translation>
        </message>
        <message>
            <source>CSV files (*.csv)</source>
            <translation>CSV 文件 (*.csv)</translation>
        </message>
        <message>
            <source>Export plots as PNG</source>
            <translation>将曲线导出为 PNG</translation>
        </message>
        <message>
            <source>PNG images (*.png)</source>
            <translation>PNG 图像 (*.png)</translation>
        </message>
        <message>
            <source>Saving {0}…</source>
            <translation>正在保存 {0}…</translation>
        </message>
        <message>
            <source>Saved {0}</source>
            <translation>已保存 {0}</translation>
        </message>
        <message>
            <source>Export failed: {0}</source>
            <translation>导出失败：{0}</translation>
        </message>
        <message>
            <source>Last</source>
            <translation>最近</translation>
        </message>
        <message>
            <source>{0} s</source>
            <translation>{0} 秒</translation>
        </message>
        <message>
            <source>Resume</source>
            <translation>继续</translation>
        </message>
        <message>
            <source>Pause</source>
            <translation>暂停</translation>
        </message>
        <message>
            <source>Freeze the plots (recording goes on)</source>
            <translation>冻结曲线（记录继续）</translation>
        </message>
        <message>
            <source>Export CSV</source>
            <translation>导出 CSV</translation>
        </message>
        <message>
            <source>Save the samples shown as a CSV file</source>
            <translation>将显示的采样数据保存为 CSV 文件</translation>
        </message>
        <message>
            <source>Export PNG</source>
            <translation>导出 PNG</translation>
        </message>
        <message>
            <source>Save the plots as an image</source>
            <translation>将曲线保存为图像</translation>
        </message>
        <message>
            <source>Joint position (deg)</source>
            <translation>关节位置（度）</translation>
        </message>
        <message>
            <source>Joint velocity (deg/s)</source>
            <translation>关节速度（度/秒）</translation>
        </message>
        <message>
            <source>TCP speed (mm/s)</source>
            <translation>TCP 速度（mm/s）</translation>
        </message>
        <message>
            <source>Following error (deg)</source>
            <translation>跟随误差（度）</translation>
        </message>
        <message>
            <source>Time axis: seconds before now</source>
            <translation>时间轴：距现在的秒数</translation>
        </message>
    </context>
    <context>
        <name>ProgramFiles</name>
        <message>
            <source>Programs folder</source>
            <translation>程序文件夹</translation>
        </message>
        <message>
            <source>Double-click a program to open it</source>
            <translation>双击程序将其打开</translation>
        </message>
        <message>
            <source>{0} (open)</source>
            <translation>{0}（已打开）</translation>
        </message>
    </context>
    <context>
        <name>ProgramPage</name>
        <message>
            <source>Program</source>
            <translation>程序</translation>
        </message>
        <message>
            <source>New</source>
            <translation>新建</translation>
        </message>
        <message>
            <source>Open…</source>
            <translation>打开…</translation>
        </message>
        <message>
            <source>Save</source>
            <translation>保存</translation>
        </message>
        <message>
            <source>Save as…</source>
            <translation>另存为…</translation>
        </message>
        <message>
            <source>Rename…</source>
            <translation>重命名…</translation>
        </message>
        <message>
            <source>Close</source>
            <translation>关闭</translation>
        </message>
        <message>
            <source>Delete…</source>
            <translation>删除…</translation>
        </message>
        <message>
            <source>Undo</source>
            <translation>撤销</translation>
        </message>
        <message>
            <source>Redo</source>
            <translation>重做</translation>
        </message>
        <message>
            <source>Find</source>
            <translation>查找</translation>
        </message>
        <message>
            <source>A new program in the programs folder</source>
            <translation>在程序文件夹中新建程序</translation>
        </message>
        <message>
            <source>Open a program of the programs folder</source>
            <translation>打开程序文件夹中的程序</translation>
        </message>
        <message>
            <source>Save (Ctrl+S): atomic, refused when the file changed on disk</source>
            <translation>保存（Ctrl+S）：原子保存；磁盘上的文件已被更改时拒绝</translation>
        </message>
        <message>
            <source>Save under another name in the programs folder</source>
            <translation>以其他名称保存到程序文件夹</translation>
        </message>
        <message>
            <source>Rename the program file</source>
            <translation>重命名程序文件</translation>
        </message>
        <message>
            <source>Close the tab (asks when there are unsaved changes)</source>
            <translation>关闭标签页（有未保存的更改时会询问）</translation>
        </message>
        <message>
            <source>Delete the program file (asks first)</source>
            <translation>删除程序文件（先询问）</translation>
        </message>
        <message>
            <source>Undo (Ctrl+Z)</source>
            <translation>撤销（Ctrl+Z）</translation>
        </message>
        <message>
            <source>Redo (Ctrl+Shift+Z)</source>
            <translation>重做（Ctrl+Shift+Z）</translation>
        </message>
        <message>
            <source>Find in the program (Ctrl+F)</source>
            <translation>在程序中查找（Ctrl+F）</translation>
        </message>
        <message>
            <source>Severity</source>
            <translation>级别</translation>
        </message>
        <message>
            <source>Line:col</source>
            <translation>行:列</translation>
        </message>
        <message>
            <source>Message</source>
            <translation>消息</translation>
        </message>
        <message>
            <source>No program open.
Double-click a program in the list, or press New or Open…</source>
            <translation>没有打开的程序。
双击列表中的程序，或按“新建”或“打开…”</translation>
        </message>
        <message>
            <source>The programs folder {0} holds no program.</source>
            <translation>程序文件夹 {0} 中没有程序。</translation>
        </message>
        <message>
            <source>Open program</source>
            <translation>打开程序</translation>
        </message>
        <message>
            <source>Program:</source>
            <translation>程序：</translation>
        </message>
        <message>
            <source>Unsaved changes</source>
            <translation>未保存的更改</translation>
        </message>
        <message>
            <source>{0} has unsaved changes. Save them?</source>
            <translation>{0} 有未保存的更改。要保存吗？</translation>
        </message>
        <message>
            <source>Reload</source>
            <translation>重新加载</translation>
        </message>
        <message>
            <source>Keep mine</source>
            <translation>保留我的</translation>
        </message>
        <message>
            <source>New program</source>
            <translation>新建程序</translation>
        </message>
        <message>
            <source>Name of the new program:</source>
            <translation>新程序的名称：</translation>
        </message>
        <message>
            <source>Overwrite?</source>
            <translation>覆盖吗？</translation>
        </message>
        <message>
            <source>{0}

Overwrite the file with the editor's text?</source>
            <translation>{0}

用编辑器中的文本覆盖该文件吗？</translation>
        </message>
        <message>
            <source>Saved {0}</source>
            <translation>已保存 {0}</translation>
        </message>
        <message>
            <source>Save as</source>
            <translation>另存为</translation>
        </message>
        <message>
            <source>Save the program as:</source>
            <translation>将程序另存为：</translation>
        </message>
        <message>
            <source>{0} is open in another tab: close it first</source>
            <translation>{0} 已在另一个标签页中打开：请先关闭</translation>
        </message>
        <message>
            <source>Replace?</source>
            <translation>替换吗？</translation>
        </message>
        <message>
            <source>{0}

Replace it?</source>
            <translation>{0}

要替换它吗？</translation>
        </message>
        <message>
            <source>Saved as {0}</source>
            <translation>已另存为 {0}</translation>
        </message>
        <message>
            <source>{0} is running: stop it before renaming</source>
            <translation>{0} 正在运行：重命名前请先停止</translation>
        </message>
        <message>
            <source>Rename program</source>
            <translation>重命名程序</translation>
        </message>
        <message>
            <source>New name:</source>
            <translation>新名称：</translation>
        </message>
        <message>
            <source>Renamed to {0}</source>
            <translation>已重命名为 {0}</translation>
        </message>
        <message>
            <source>{0} is running: stop it before closing it</source>
            <translation>{0} 正在运行：关闭前请先停止</translation>
        </message>
        <message>
            <source>{0} is running: stop it before deleting it</source>
            <translation>{0} 正在运行：删除前请先停止</translation>
        </message>
        <message>
            <source>Delete program</source>
            <translation>删除程序</translation>
        </message>
        <message>
            <source>Delete {0} from the programs folder? This cannot be undone.</source>
            <translation>从程序文件夹中删除 {0} 吗？此操作无法撤销。</translation>
        </message>
        <message>
            <source>Its unsaved changes in the editor are lost too.</source>
            <translation>编辑器中未保存的更改也会丢失。</translation>
        </message>
        <message>
            <source>Deleted {0}</source>
            <translation>已删除 {0}</translation>
        </message>
        <message>
            <source>{0} was changed on disk by another program.</source>
            <translation>{0} 已被其他程序在磁盘上更改。</translation>
        </message>
        <message>
            <source>Reload it? Your unsaved changes would be lost (undo brings them back).</source>
            <translation>重新加载吗？未保存的更改将丢失（可用撤销找回）。</translation>
        </message>
        <message>
            <source>Reload it?</source>
            <translation>重新加载吗？</translation>
        </message>
        <message>
            <source>{0} was deleted on disk. Save to write it again.</source>
            <translation>{0} 已在磁盘上被删除。保存即可重新写入。</translation>
        </message>
        <message>
            <source>Reload program</source>
            <translation>重新加载程序</translation>
        </message>
        <message>
            <source>Discard the unsaved changes of {0} and reload it from disk?</source>
            <translation>放弃 {0} 未保存的更改并从磁盘重新加载吗？</translation>
        </message>
        <message>
            <source>Reloaded {0}</source>
            <translation>已重新加载 {0}</translation>
        </message>
        <message>
            <source>{0}: the editor's text is kept; Save overwrites the file</source>
            <translation>{0}：保留编辑器中的文本；保存将覆盖该文件</translation>
        </message>
        <message>
            <source>Open a program first: there is no program to add the lines to</source>
            <translation>请先打开程序：没有可添加程序行的程序</translation>
        </message>
        <message>
            <source>The compiler failed: {0}</source>
            <translation>编译器出错：{0}</translation>
        </message>
        <message>
            <source>Compiled: no errors, {0} warning(s), {1} note(s)</source>
            <translation>编译完成：无错误，{0} 个警告，{1} 个提示</translation>
        </message>
        <message>
            <source>Compile failed: {0} error(s), {1} warning(s)</source>
            <translation>编译失败：{0} 个错误，{1} 个警告</translation>
        </message>
        <message>
            <source>Problems</source>
            <translation>问题</translation>
        </message>
        <message>
            <source> (compiling…)</source>
            <translation>（正在编译…）</translation>
        </message>
        <message>
            <source>Problems: {0} error(s), {1} warning(s), {2} note(s)</source>
            <translation>问题：{0} 个错误，{1} 个警告，{2} 个提示</translation>
        </message>
        <message>
            <source>error</source>
            <translation>错误</translation>
        </message>
        <message>
            <source>warning</source>
            <translation>警告</translation>
        </message>
        <message>
            <source>note</source>
            <translation>提示</translation>
        </message>
        <message>
            <source>MANUAL: the hold-to-run lease did not come: press again</source>
            <translation>手动模式：未获得按住运行授权：请重新按下</translation>
        </message>
        <message>
            <source>{0} is {1}: stop it to edit</source>
            <translation>{0} {1}：停止后才能编辑</translation>
        </message>
        <message>
            <source>The hold-to-run lease lapsed while the button was held (the HMI did not answer in time): release it and press again to continue</source>
            <translation>按住按钮期间按住运行授权已失效（HMI 未及时响应）：请松开后再次按下以继续</translation>
        </message>
        <message>
            <source>{0} (statement {1} of {2}, {3} executed)</source>
            <translation>{0}（第 {1} / {2} 条语句，已执行 {3} 条）</translation>
        </message>
        <message>
            <source> (hold to run; release pauses)</source>
            <translation>（按住运行；松开暂停）</translation>
        </message>
        <message>
            <source>Run the program</source>
            <translation>运行程序</translation>
        </message>
        <message>
            <source>Execute one statement, then pause</source>
            <translation>执行一条语句后暂停</translation>
        </message>
        <message>
            <source>Continue the paused program</source>
            <translation>继续已暂停的程序</translation>
        </message>
        <message>
            <source>Run from the statement at the cursor</source>
            <translation>从光标处的语句开始运行</translation>
        </message>
        <message>
            <source>Pause on the path</source>
            <translation>在路径上暂停</translation>
        </message>
        <message>
            <source>Stop the program (controlled stop on the path)</source>
            <translation>停止程序（沿路径受控停止）</translation>
        </message>
        <message>
            <source>Back to the first statement</source>
            <translation>回到第一条语句</translation>
        </message>
        <message>
            <source>Compile the program (F7)</source>
            <translation>编译程序（F7）</translation>
        </message>
        <message>
            <source>line {0}: %p %</source>
            <translation>第 {0} 行：%p %</translation>
        </message>
    </context>
    <context>
        <name>RecoveryKeeper</name>
        <message>
            <source>{0}, autosaved {1}</source>
            <translation>{0}，自动保存于 {1}</translation>
        </message>
        <message>
            <source>Recover unsaved programs</source>
            <translation>恢复未保存的程序</translation>
        </message>
        <message>
            <source>er50hmi did not close normally last time. The editor had unsaved changes of:
{0}

Restore them into the editor? They come back as unsaved changes; the program files stay as they are until you save. No: the autosaved texts are deleted.</source>
            <translation>er50hmi 上次没有正常关闭。编辑器中以下程序有未保存的修改：
{0}

要将它们恢复到编辑器中吗？它们将作为未保存的修改恢复；在您保存之前程序文件保持不变。选择“否”：删除自动保存的文本。</translation>
        </message>
        <message>
            <source>The autosaved texts were deleted.</source>
            <translation>自动保存的文本已删除。</translation>
        </message>
        <message>
            <source>Restored the unsaved changes of {0}: save to keep them.</source>
            <translation>已恢复 {0} 的未保存修改：请保存以保留。</translation>
        </message>
        <message>
            <source>cannot autosave {0} to {1}: {2}</source>
            <translation>无法将 {0} 自动保存到 {1}：{2}</translation>
        </message>
    </context>
    <context>
        <name>RobotView</name>
        <message>
            <source>Not live: last known pose</source>
            <translation>非实时：最后已知位姿</translation>
        </message>
        <message>
            <source>The controller is not connected ({0}); the robot is drawn where it was last reported</source>
            <translation>控制器未连接（{0}）；机器人显示在最后报告的位置</translation>
        </message>
        <message>
            <source>Fit</source>
            <translation>适应窗口</translation>
        </message>
        <message>
            <source>Show the whole robot, path and trace (or double-click the view)</source>
            <translation>显示整个机器人、路径和轨迹（或双击视图）</translation>
        </message>
        <message>
            <source>Iso</source>
            <translation>等轴测</translation>
        </message>
        <message>
            <source>Front</source>
            <translation>前视</translation>
        </message>
        <message>
            <source>Side</source>
            <translation>侧视</translation>
        </message>
        <message>
            <source>Top</source>
            <translation>俯视</translation>
        </message>
        <message>
            <source>View from this side, fitted</source>
            <translation>从此方向观察并适应窗口</translation>
        </message>
        <message>
            <source>Trace</source>
            <translation>轨迹</translation>
        </message>
        <message>
            <source>Show the path the TCP took</source>
            <translation>显示 TCP 走过的路径</translation>
        </message>
        <message>
            <source>Clear trace</source>
            <translation>清除轨迹</translation>
        </message>
        <message>
            <source>Drag: orbit · right-drag or Ctrl+drag: pan · wheel: zoom · double-click: fit</source>
            <translation>拖动：旋转 · 右键拖动或 Ctrl+拖动：平移 · 滚轮：缩放 · 双击：适应窗口</translation>
        </message>
    </context>
    <context>
        <name>RunPanel</name>
        <message>
            <source>Compile</source>
            <translation>编译</translation>
        </message>
        <message>
            <source>Pause</source>
            <translation>暂停</translation>
        </message>
        <message>
            <source>Stop</source>
            <translation>停止</translation>
        </message>
        <message>
            <source>Reset program</source>
            <translation>复位程序</translation>
        </message>
        <message>
            <source>Override</source>
            <translation>倍率</translation>
        </message>
        <message>
            <source>Program status</source>
            <translation>程序状态</translation>
        </message>
        <message>
            <source>State</source>
            <translation>状态</translation>
        </message>
        <message>
            <source>Line</source>
            <translation>行</translation>
        </message>
        <message>
            <source>Statement</source>
            <translation>语句</translation>
        </message>
        <message>
            <source>Progress</source>
            <translation>进度</translation>
        </message>
        <message>
            <source>Robot</source>
            <translation>机器人</translation>
        </message>
        <message>
            <source>Message</source>
            <translation>消息</translation>
        </message>
        <message>
            <source> (hold)</source>
            <translation>（按住）</translation>
        </message>
        <message>
            <source>Run</source>
            <translation>运行</translation>
        </message>
        <message>
            <source>Step</source>
            <translation>单步</translation>
        </message>
        <message>
            <source>Resume</source>
            <translation>继续</translation>
        </message>
        <message>
            <source>Run from cursor</source>
            <translation>从光标处运行</translation>
        </message>
        <message>
            <source>Disabled</source>
            <translation>未使能</translation>
        </message>
        <message>
            <source>Standby</source>
            <translation>待机</translation>
        </message>
        <message>
            <source>Moving</source>
            <translation>运动中</translation>
        </message>
        <message>
            <source>Homing</source>
            <translation>回原点</translation>
        </message>
        <message>
            <source>Stopping</source>
            <translation>停止中</translation>
        </message>
        <message>
            <source>Error stop</source>
            <translation>错误停止</translation>
        </message>
        <message>
            <source> (paused)</source>
            <translation>（已暂停）</translation>
        </message>
        <message>
            <source>MANUAL</source>
            <translation>手动</translation>
        </message>
        <message>
            <source>AUTOMATIC</source>
            <translation>自动</translation>
        </message>
        <message>
            <source>tool {0} · frame {1}</source>
            <translation>工具 {0} · 坐标系 {1}</translation>
        </message>
        <message>
            <source>Idle — not started</source>
            <translation>空闲 — 未启动</translation>
        </message>
        <message>
            <source>Idle</source>
            <translation>空闲</translation>
        </message>
        <message>
            <source>Running</source>
            <translation>运行中</translation>
        </message>
        <message>
            <source>Stepping</source>
            <translation>单步执行中</translation>
        </message>
        <message>
            <source>Paused</source>
            <translation>已暂停</translation>
        </message>
        <message>
            <source>Stopped</source>
            <translation>已停止</translation>
        </message>
        <message>
            <source>Error</source>
            <translation>错误</translation>
        </message>
        <message>
            <source>{0} — {1}</source>
            <translation>{0} — {1}</translation>
        </message>
    </context>
    <context>
        <name>SafetyPanel</name>
        <message>
            <source>Reset</source>
            <translation>复位</translation>
        </message>
        <message>
            <source>Stop</source>
            <translation>停止</translation>
        </message>
        <message>
            <source>Release stop</source>
            <translation>解除停止</translation>
        </message>
        <message>
            <source>EMERGENCY
STOP
(latched)</source>
            <translation>急停
（已锁定）</translation>
        </message>
        <message>
            <source>EMERGENCY
STOP</source>
            <translation>急停</translation>
        </message>
        <message>
            <source>Emergency stop (F12 or Pause key, from any page)</source>
            <translation>急停（F12 或 Pause 键，在任何页面均有效）</translation>
        </message>
        <message>
            <source>Clear the emergency stop or error (never moves the robot)</source>
            <translation>清除急停或错误（不会使机器人运动）</translation>
        </message>
        <message>
            <source>Power on</source>
            <translation>上电</translation>
        </message>
        <message>
            <source>Power off</source>
            <translation>下电</translation>
        </message>
        <message>
            <source>Switch the drives on</source>
            <translation>驱动器上电</translation>
        </message>
        <message>
            <source>Switch the drives off</source>
            <translation>驱动器下电</translation>
        </message>
        <message>
            <source>Home (hold)</source>
            <translation>回原点（按住）</translation>
        </message>
        <message>
            <source>Home</source>
            <translation>回原点</translation>
        </message>
        <message>
            <source>Move to the home position</source>
            <translation>移动到原点位置</translation>
        </message>
        <message>
            <source> (hold to move; release stops)</source>
            <translation>（按住运动；松开即停）</translation>
        </message>
        <message>
            <source>Controlled stop on the path</source>
            <translation>沿路径受控停止</translation>
        </message>
    </context>
    <context>
        <name>SettingsPage</name>
        <message>
            <source>Settings</source>
            <translation>设置</translation>
        </message>
        <message>
            <source>Language</source>
            <translation>语言</translation>
        </message>
        <message>
            <source>Language of the HMI</source>
            <translation>界面语言</translation>
        </message>
        <message>
            <source>Applies at once and is kept for the next start</source>
            <translation>立即生效，并在下次启动时保留</translation>
        </message>
        <message>
            <source>Programs folder</source>
            <translation>程序文件夹</translation>
        </message>
        <message>
            <source>Choose…</source>
            <translation>选择…</translation>
        </message>
        <message>
            <source>Default</source>
            <translation>默认</translation>
        </message>
        <message>
            <source>Use the default programs folder</source>
            <translation>使用默认程序文件夹</translation>
        </message>
        <message>
            <source>Cell</source>
            <translation>工作站</translation>
        </message>
        <message>
            <source>Robot file</source>
            <translation>机器人文件</translation>
        </message>
        <message>
            <source>Robot model</source>
            <translation>机器人型号</translation>
        </message>
        <message>
            <source>Cycle period</source>
            <translation>控制周期</translation>
        </message>
        <message>
            <source>Cell folder</source>
            <translation>工作站文件夹</translation>
        </message>
        <message>
            <source>Settings file</source>
            <translation>设置文件</translation>
        </message>
        <message>
            <source>Jog keys</source>
            <translation>点动按键</translation>
        </message>
        <message>
            <source>Keyboard jog on the jog pages: hold the key to jog, release to stop. Double-click a key cell (or Set key) and press the key; Del clears. No key is bound by default; F12 and Pause are the emergency stop.</source>
            <translation>在点动页面用键盘点动：按住按键点动，松开即停。双击按键单元格（或点“设置按键”），然后按下按键；Del 清除。默认不绑定任何按键；F12 和 Pause 为急停键。</translation>
        </message>
        <message>
            <source>Action</source>
            <translation>动作</translation>
        </message>
        <message>
            <source>Page</source>
            <translation>页面</translation>
        </message>
        <message>
            <source>Key</source>
            <translation>按键</translation>
        </message>
        <message>
            <source>Joint jog</source>
            <translation>关节点动</translation>
        </message>
        <message>
            <source>Cartesian jog</source>
            <translation>笛卡尔点动</translation>
        </message>
        <message>
            <source>Set key…</source>
            <translation>设置按键…</translation>
        </message>
        <message>
            <source>Clear key</source>
            <translation>清除按键</translation>
        </message>
        <message>
            <source>Clear all</source>
            <translation>全部清除</translation>
        </message>
        <message>
            <source>{0:g} ms</source>
            <translation>{0:g} ms</translation>
        </message>
        <message>
            <source>{0} is not a jog action</source>
            <translation>{0} 不是点动动作</translation>
        </message>
        <message>
            <source>{0} is not a key</source>
            <translation>{0} 不是按键</translation>
        </message>
        <message>
            <source>{0} is the emergency stop key</source>
            <translation>{0} 是急停键</translation>
        </message>
        <message>
            <source>{0} is needed to move between and press the controls</source>
            <translation>{0} 用于切换和按下控件，不能占用</translation>
        </message>
        <message>
            <source>{0} is already the key of {1}: clear it there first</source>
            <translation>{0} 已是 {1} 的按键：请先在那里清除</translation>
        </message>
        <message>
            <source>Key not set: {0}</source>
            <translation>未设置按键：{0}</translation>
        </message>
        <message>
            <source>(none)</source>
            <translation>（无）</translation>
        </message>
        <message>
            <source>Press the key for {0} (Del clears it, Esc cancels)</source>
            <translation>请按下 {0} 的按键（Del 清除，Esc 取消）</translation>
        </message>
        <message>
            <source>no folder given</source>
            <translation>未指定文件夹</translation>
        </message>
        <message>
            <source>{0} does not exist</source>
            <translation>{0} 不存在</translation>
        </message>
        <message>
            <source>{0} is not a folder</source>
            <translation>{0} 不是文件夹</translation>
        </message>
        <message>
            <source>{0} cannot be written</source>
            <translation>{0} 无法写入</translation>
        </message>
        <message>
            <source>Folder not changed: {0}</source>
            <translation>文件夹未更改：{0}</translation>
        </message>
        <message>
            <source>In use now: {0} (given on the command line with --dir). The folder above is used when er50hmi starts without --dir.</source>
            <translation>当前使用：{0}（由命令行 --dir 指定）。不带 --dir 启动 er50hmi 时使用上面的文件夹。</translation>
        </message>
        <message>
            <source>In use now.</source>
            <translation>当前正在使用。</translation>
        </message>
        <message>
            <source>Used from the next start of er50hmi (open programs stay where they are). In use now: {0}</source>
            <translation>下次启动 er50hmi 时生效（已打开的程序保持原位置）。当前使用：{0}</translation>
        </message>
    </context>
    <context>
        <name>SpeedModeBar</name>
        <message>
            <source>Speed</source>
            <translation>速度</translation>
        </message>
        <message>
            <source>Slow</source>
            <translation>低速</translation>
        </message>
        <message>
            <source>Middle</source>
            <translation>中速</translation>
        </message>
        <message>
            <source>High</source>
            <translation>高速</translation>
        </message>
        <message>
            <source>Jog speed mode (MANUAL caps the TCP at 250 mm/s)</source>
            <translation>点动速度档（手动模式下 TCP 限速 250 mm/s）</translation>
        </message>
    </context>
    <context>
        <name>StepBar</name>
        <message>
            <source>Jog</source>
            <translation>点动</translation>
        </message>
        <message>
            <source>Continuous</source>
            <translation>连续</translation>
        </message>
        <message>
            <source>Move while the button is held</source>
            <translation>按住按钮时运动</translation>
        </message>
        <message>
            <source>One step of {0} {1} per press (hold until it is done)</source>
            <translation>每按一次移动 {0} {1}（按住直到完成）</translation>
        </message>
        <message>
            <source>deg</source>
            <translation>度</translation>
        </message>
        <message>
            <source>mm / deg</source>
            <translation>mm / 度</translation>
        </message>
    </context>
    <context>
        <name>TeachPage</name>
        <message>
            <source>Teach</source>
            <translation>示教</translation>
        </message>
        <message>
            <source>No program is open. Open or create one on the Program page; its points appear here.</source>
            <translation>没有打开的程序。请在“程序”页面打开或新建程序；其点位将显示在这里。</translation>
        </message>
        <message>
            <source>Go to the Program page</source>
            <translation>转到“程序”页面</translation>
        </message>
        <message>
            <source>Undo</source>
            <translation>撤销</translation>
        </message>
        <message>
            <source>Redo</source>
            <translation>重做</translation>
        </message>
        <message>
            <source>Save</source>
            <translation>保存</translation>
        </message>
        <message>
            <source>Save the program (the same atomic save as the editor)</source>
            <translation>保存程序（与编辑器相同的原子保存）</translation>
        </message>
        <message>
            <source>Name</source>
            <translation>名称</translation>
        </message>
        <message>
            <source>Tool</source>
            <translation>工具</translation>
        </message>
        <message>
            <source>Configuration</source>
            <translation>姿态配置</translation>
        </message>
        <message>
            <source>Show</source>
            <translation>显示</translation>
        </message>
        <message>
            <source>Pose</source>
            <translation>位姿</translation>
        </message>
        <message>
            <source>Joints</source>
            <translation>关节</translation>
        </message>
        <message>
            <source>Pose and joints</source>
            <translation>位姿和关节角</translation>
        </message>
        <message>
            <source>Record</source>
            <translation>记录</translation>
        </message>
        <message>
            <source>Insert before</source>
            <translation>在前插入</translation>
        </message>
        <message>
            <source>Insert after</source>
            <translation>在后插入</translation>
        </message>
        <message>
            <source>Rename…</source>
            <translation>重命名…</translation>
        </message>
        <message>
            <source>Delete</source>
            <translation>删除</translation>
        </message>
        <message>
            <source>Record the current pose (actual joints, active tool) as a new point</source>
            <translation>将当前位姿（实际关节角、当前工具）记录为新点位</translation>
        </message>
        <message>
            <source>Record the current pose as a new point before the selected one</source>
            <translation>将当前位姿记录为新点位，插入到所选点位之前</translation>
        </message>
        <message>
            <source>Record the current pose as a new point after the selected one</source>
            <translation>将当前位姿记录为新点位，插入到所选点位之后</translation>
        </message>
        <message>
            <source>Rename the selected point and every line using it</source>
            <translation>重命名所选点位及所有使用它的程序行</translation>
        </message>
        <message>
            <source>Delete the selected point (refused while it is used)</source>
            <translation>删除所选点位（仍被使用时拒绝）</translation>
        </message>
        <message>
            <source>Speed</source>
            <translation>速度</translation>
        </message>
        <message>
            <source>Program lines from the selected points</source>
            <translation>由所选点位生成程序行</translation>
        </message>
        <message>
            <source>Insert at cursor</source>
            <translation>在光标处插入</translation>
        </message>
        <message>
            <source>Insert the line(s) at the editor's cursor</source>
            <translation>在编辑器光标处插入程序行</translation>
        </message>
        <message>
            <source>Program: {0}{1} — {2} points</source>
            <translation>程序：{0}{1} — {2} 个点位</translation>
        </message>
        <message>
            <source>Not changed: {0}</source>
            <translation>未更改：{0}</translation>
        </message>
        <message>
            <source>line {0}</source>
            <translation>第 {0} 行</translation>
        </message>
        <message>
            <source>(pose only)</source>
            <translation>（仅位姿）</translation>
        </message>
        <message>
            <source>front</source>
            <translation>前</translation>
        </message>
        <message>
            <source>rear</source>
            <translation>后</translation>
        </message>
        <message>
            <source>up</source>
            <translation>上</translation>
        </message>
        <message>
            <source>down</source>
            <translation>下</translation>
        </message>
        <message>
            <source>noflip</source>
            <translation>不翻转</translation>
        </message>
        <message>
            <source>flip</source>
            <translation>翻转</translation>
        </message>
        <message>
            <source>no program is open</source>
            <translation>没有打开的程序</translation>
        </message>
        <message>
            <source>the robot is moving: record at standstill</source>
            <translation>机器人正在运动：请在静止时记录</translation>
        </message>
        <message>
            <source>the active tool {0} has no known pose</source>
            <translation>当前工具 {0} 没有已知位姿</translation>
        </message>
        <message>
            <source>select the point to insert next to first</source>
            <translation>请先选择要在其旁边插入的点位</translation>
        </message>
        <message>
            <source>Not recorded: {0}</source>
            <translation>未记录：{0}</translation>
        </message>
        <message>
            <source>Recorded {0} (tool {1})</source>
            <translation>已记录 {0}（工具 {1}）</translation>
        </message>
        <message>
            <source>Not deleted: {0}</source>
            <translation>未删除：{0}</translation>
        </message>
        <message>
            <source>Deleted {0}</source>
            <translation>已删除 {0}</translation>
        </message>
        <message>
            <source>Rename point</source>
            <translation>重命名点位</translation>
        </message>
        <message>
            <source>New name for {0} (its uses are renamed too):</source>
            <translation>{0} 的新名称（所有引用也会一并重命名）：</translation>
        </message>
        <message>
            <source>Not renamed: {0}</source>
            <translation>未重命名：{0}</translation>
        </message>
        <message>
            <source>Renamed {0} to {1}</source>
            <translation>已将 {0} 重命名为 {1}</translation>
        </message>
        <message>
            <source>Refused: {0}</source>
            <translation>已拒绝：{0}</translation>
        </message>
        <message>
            <source>{0} changed</source>
            <translation>{0} 已更改</translation>
        </message>
        <message>
            <source>Not saved: {0}</source>
            <translation>未保存：{0}</translation>
        </message>
        <message>
            <source>Saved {0}</source>
            <translation>已保存 {0}</translation>
        </message>
        <message>
            <source>select a point first</source>
            <translation>请先选择一个点位</translation>
        </message>
        <message>
            <source>a program is running: stop it on the Program page first</source>
            <translation>程序正在运行：请先在“程序”页面停止</translation>
        </message>
        <message>
            <source>the robot is busy: wait until it stands still</source>
            <translation>机器人忙：请等待其静止</translation>
        </message>
        <message>
            <source>Cannot move: {0}</source>
            <translation>无法移动：{0}</translation>
        </message>
        <message>
            <source>Moving to {0}</source>
            <translation>正在移动到 {0}</translation>
        </message>
        <message>
            <source>select one or more points in the table</source>
            <translation>请在表格中选择一个或多个点位</translation>
        </message>
        <message>
            <source>MoveC needs 2 points (via, end) or 3 (start, via, end); {0} selected</source>
            <translation>MoveC 需要 2 个点位（中间点、终点）或 3 个（起点、中间点、终点）；已选择 {0} 个</translation>
        </message>
        <message>
            <source>No line: {0}</source>
            <translation>未生成程序行：{0}</translation>
        </message>
        <message>
            <source>Inserted {0} line(s) at the editor's cursor</source>
            <translation>已在编辑器光标处插入 {0} 行</translation>
        </message>
        <message>
            <source>Move to point (hold)</source>
            <translation>移动到点位（按住）</translation>
        </message>
        <message>
            <source>Move to point</source>
            <translation>移动到点位</translation>
        </message>
        <message>
            <source>MoveJ to the selected point's joints</source>
            <translation>以 MoveJ 移动到所选点位的关节角</translation>
        </message>
        <message>
            <source> (hold to move; release stops)</source>
            <translation>（按住运动；松开即停）</translation>
        </message>
    </context>
    <context>
        <name>ToolCalibrationPanel</name>
        <message>
            <source>Tool name</source>
            <translation>工具名称</translation>
        </message>
        <message>
            <source>Largest residual allowed</source>
            <translation>允许的最大残差</translation>
        </message>
        <message>
            <source>Touch</source>
            <translation>接触点</translation>
        </message>
        <message>
            <source>Joints J1..J6 (°)</source>
            <translation>关节 J1..J6（°）</translation>
        </message>
        <message>
            <source>Residual</source>
            <translation>残差</translation>
        </message>
        <message>
            <source>Record touch</source>
            <translation>记录接触点</translation>
        </message>
        <message>
            <source>Remove touch</source>
            <translation>删除接触点</translation>
        </message>
        <message>
            <source>Start again</source>
            <translation>重新开始</translation>
        </message>
        <message>
            <source>Save tool</source>
            <translation>保存工具</translation>
        </message>
        <message>
            <source>Not recorded: {0}</source>
            <translation>未记录：{0}</translation>
        </message>
        <message>
            <source>The calibration failed: {0}</source>
            <translation>标定失败：{0}</translation>
        </message>
        <message>
            <source>Step 1 of {0}: fix a sharp reference tip in the cell. Jog the tool's tip onto it and press Record touch.</source>
            <translation>第 1 步，共 {0} 步：在工作站中固定一个尖锐的参考尖点。将工具尖端点动到该尖点上，然后按“记录接触点”。</translation>
        </message>
        <message>
            <source>Step {0} of {1}: touch the same tip again from a clearly different orientation (tilt the tool by 30° or more, about another axis each time), then press Record touch.</source>
            <translation>第 {0} 步，共 {1} 步：以明显不同的姿态再次接触同一尖点（每次绕不同的轴将工具倾斜 30° 以上），然后按“记录接触点”。</translation>
        </message>
        <message>
            <source>{0} touches recorded. Check the residuals; record more touches to improve the result, remove a bad one, or save the tool.</source>
            <translation>已记录 {0} 个接触点。请检查残差；可记录更多接触点以改善结果、删除不良接触点，或保存工具。</translation>
        </message>
        <message>
            <source>Computing…</source>
            <translation>正在计算…</translation>
        </message>
        <message>
            <source>TCP in the flange frame: x y z = {0} mm (tip at {1} mm in the base frame); largest residual {2:.3f} mm, rms {3:.3f} mm; orientations up to {4:.0f}° apart, {5:.0f}° in the weakest direction.</source>
            <translation>法兰坐标系下的 TCP：x y z = {0} mm（尖点在基坐标系中的位置 {1} mm）；最大残差 {2:.3f} mm，均方根 {3:.3f} mm；姿态最大相差 {4:.0f}°，最弱方向上相差 {5:.0f}°。</translation>
        </message>
        <message>
            <source>Refused: {0}</source>
            <translation>已拒绝：{0}</translation>
        </message>
        <message>
            <source>Record the actual joints as a touch of the tip</source>
            <translation>将实际关节角记录为一次尖点接触</translation>
        </message>
        <message>
            <source>Save the tool in the cell folder and apply it to the controller</source>
            <translation>将工具保存到工作站文件夹并应用到控制器</translation>
        </message>
        <message>
            <source>record at least {0} touches first</source>
            <translation>请先记录至少 {0} 个接触点</translation>
        </message>
        <message>
            <source>the calibration is being computed</source>
            <translation>正在计算标定结果</translation>
        </message>
        <message>
            <source>Not saved: {0}</source>
            <translation>未保存：{0}</translation>
        </message>
    </context>
    <context>
        <name>UserFrameCalibrationPanel</name>
        <message>
            <source>Frame name</source>
            <translation>坐标系名称</translation>
        </message>
        <message>
            <source>Record origin</source>
            <translation>记录原点</translation>
        </message>
        <message>
            <source>Record point on +x</source>
            <translation>记录 +x 轴上的点</translation>
        </message>
        <message>
            <source>Record point in the xy plane</source>
            <translation>记录 xy 平面内的点</translation>
        </message>
        <message>
            <source>Start again</source>
            <translation>重新开始</translation>
        </message>
        <message>
            <source>Save user frame</source>
            <translation>保存用户坐标系</translation>
        </message>
        <message>
            <source>the active tool {0} has no known pose</source>
            <translation>当前工具 {0} 没有已知位姿</translation>
        </message>
        <message>
            <source>Not recorded: {0}</source>
            <translation>未记录：{0}</translation>
        </message>
        <message>
            <source>the origin</source>
            <translation>原点</translation>
        </message>
        <message>
            <source>a point on the +x axis</source>
            <translation>+x 轴上的一点</translation>
        </message>
        <message>
            <source>a point in the xy plane (on the +y side)</source>
            <translation>xy 平面内的一点（+y 一侧）</translation>
        </message>
        <message>
            <source>Touch {0} with the TCP of the active tool ({1}) and press its button.</source>
            <translation>用当前工具（{1}）的 TCP 接触{0}，然后按对应按钮。</translation>
        </message>
        <message>
            <source>All three points recorded: check the result and save.</source>
            <translation>三个点均已记录：请检查结果并保存。</translation>
        </message>
        <message>
            <source>Frame pose x y z a b c = {0}; the x axis is {1:.1f} mm long, the xy point {2:.1f} mm off it.</source>
            <translation>坐标系位姿 x y z a b c = {0}；x 轴长 {1:.1f} mm，xy 点距其 {2:.1f} mm。</translation>
        </message>
        <message>
            <source>Refused: {0}</source>
            <translation>已拒绝：{0}</translation>
        </message>
        <message>
            <source>Record the TCP of the actual joints</source>
            <translation>记录实际关节角对应的 TCP</translation>
        </message>
        <message>
            <source>Save the frame in the cell folder and apply it to the controller</source>
            <translation>将坐标系保存到工作站文件夹并应用到控制器</translation>
        </message>
        <message>
            <source>record the three points first</source>
            <translation>请先记录三个点</translation>
        </message>
        <message>
            <source>the frame is being computed</source>
            <translation>正在计算坐标系</translation>
        </message>
        <message>
            <source>Not saved: {0}</source>
            <translation>未保存：{0}</translation>
        </message>
    </context>
    <context>
        <name>core</name>
        <message>
            <source>MANUAL</source>
            <translation>手动</translation>
        </message>
        <message>
            <source>AUTOMATIC</source>
            <translation>自动</translation>
        </message>
        <message>
            <source>nothing to reset: no error</source>
            <translation>无需复位：没有错误</translation>
        </message>
        <message>
            <source>controller lost: the motion process is not running</source>
            <translation>控制器丢失：运动进程未运行</translation>
        </message>
        <message>
            <source>controller not responding: no new status from the motion process</source>
            <translation>控制器无响应：运动进程没有新的状态</translation>
        </message>
        <message>
            <source>emergency stop is latched: reset first</source>
            <translation>急停已锁定：请先复位</translation>
        </message>
        <message>
            <source>the robot is moving: stop it before switching the power off</source>
            <translation>机器人正在运动：下电前请先停止</translation>
        </message>
        <message>
            <source>the robot is braking: switch the power off when it stands still</source>
            <translation>机器人正在制动：静止后再下电</translation>
        </message>
        <message>
            <source>the drives are already off</source>
            <translation>驱动器已经下电</translation>
        </message>
        <message>
            <source>the robot is still braking: reset when it stands still and the drives are off</source>
            <translation>机器人仍在制动：静止且驱动器下电后再复位</translation>
        </message>
        <message>
            <source>the emergency stop chain is open: close it (release the E-stop buttons) before the reset</source>
            <translation>急停回路断开：复位前请先闭合（松开急停按钮）</translation>
        </message>
        <message>
            <source>the operating mode can only change at standstill</source>
            <translation>只能在静止时切换操作模式</translation>
        </message>
        <message>
            <source>the drives are not powered: switch the power on first</source>
            <translation>驱动器未上电：请先上电</translation>
        </message>
        <message>
            <source>a stop is active: release the stop first</source>
            <translation>停止处于生效状态：请先解除停止</translation>
        </message>
        <message>
            <source>jog is only allowed in MANUAL mode</source>
            <translation>只有手动模式下才允许点动</translation>
        </message>
        <message>
            <source>motion is queued: let it finish or stop it before jogging</source>
            <translation>有运动在队列中：点动前请等待其完成或停止</translation>
        </message>
        <message>
            <source>a jog is active: release it first</source>
            <translation>正在点动：请先松开</translation>
        </message>
        <message>
            <source>homing needs the group at standstill with no motion queued</source>
            <translation>回原点需要机器人组静止且队列中没有运动</translation>
        </message>
        <message>
            <source>the drives are not powered</source>
            <translation>驱动器未上电</translation>
        </message>
        <message>
            <source>the robot is in error stop</source>
            <translation>机器人处于错误停止状态</translation>
        </message>
        <message>
            <source>already paused</source>
            <translation>已经暂停</translation>
        </message>
        <message>
            <source>nothing is moving</source>
            <translation>没有运动</translation>
        </message>
        <message>
            <source>nothing is paused</source>
            <translation>没有暂停的运动</translation>
        </message>
        <message>
            <source>the tool can only change at standstill with no motion queued</source>
            <translation>只能在静止且队列中没有运动时更换工具</translation>
        </message>
        <message>
            <source>the jog frame cannot change during a jog</source>
            <translation>点动过程中不能更改点动坐标系</translation>
        </message>
        <message>
            <source>the active tool cannot change while moving</source>
            <translation>运动中不能更改当前工具</translation>
        </message>
        <message>
            <source>no stop is held</source>
            <translation>没有保持的停止</translation>
        </message>
        <message>
            <source>not recording</source>
            <translation>未在记录</translation>
        </message>
        <message>
            <source>outputs can be forced only in MANUAL mode (in AUTOMATIC the program sets them)</source>
            <translation>只有在手动模式下才能强制输出（自动模式下由程序设置）</translation>
        </message>
        <message>
            <source>switch the power off before changing the coupling compensation (the setpoints would jump)</source>
            <translation>更改耦合补偿前请先下电（否则设定值会跳变）</translation>
        </message>
        <message>
            <source>the drives are already on</source>
            <translation>驱动器已经上电</translation>
        </message>
        <message>
            <source>run the program</source>
            <translation>运行程序</translation>
        </message>
        <message>
            <source>step</source>
            <translation>单步执行</translation>
        </message>
        <message>
            <source>resume</source>
            <translation>继续</translation>
        </message>
        <message>
            <source>hold-to-run released</source>
            <translation>按住运行已松开</translation>
        </message>
        <message>
            <source>a Pause sent to the controller, or the client heartbeat lost</source>
            <translation>控制器收到暂停命令，或客户端心跳丢失</translation>
        </message>
        <message>
            <source>the program is not running</source>
            <translation>程序未运行</translation>
        </message>
        <message>
            <source>the program is running</source>
            <translation>程序正在运行</translation>
        </message>
        <message>
            <source>the program is paused</source>
            <translation>程序已暂停</translation>
        </message>
        <message>
            <source>the program is executing a step</source>
            <translation>程序正在执行单步</translation>
        </message>
        <message>
            <source>the program is stopped</source>
            <translation>程序已停止</translation>
        </message>
        <message>
            <source>the program stopped with an error</source>
            <translation>程序因错误而停止</translation>
        </message>
        <message>
            <source>pause or stop it first</source>
            <translation>请先暂停或停止</translation>
        </message>
        <message>
            <source>resume or stop it</source>
            <translation>请继续或停止</translation>
        </message>
        <message>
            <source>stop it first</source>
            <translation>请先停止</translation>
        </message>
        <message>
            <source>run or step it first</source>
            <translation>请先运行或单步执行</translation>
        </message>
        <message>
            <source>run it to continue where it stopped, or reset it</source>
            <translation>运行以从停止处继续，或将其复位</translation>
        </message>
        <message>
            <source>reset it, or run it again</source>
            <translation>请复位，或重新运行</translation>
        </message>
        <message>
            <source>MANUAL mode: hold the enabling (hold-to-run) button</source>
            <translation>手动模式：请按住使能（按住运行）按钮</translation>
        </message>
        <message>
            <source>error reset: robot at standstill</source>
            <translation>错误已复位：机器人静止</translation>
        </message>
        <message>
            <source>error reset: drives disabled</source>
            <translation>错误已复位：驱动器已禁用</translation>
        </message>
        <message>
            <source>client heartbeat lost: motion stopped on its path (Resume to continue)</source>
            <translation>客户端心跳丢失：运动已在路径上停止（按“继续”恢复）</translation>
        </message>
        <message>
            <source>the robot moved since this motion was planned; send it again</source>
            <translation>规划此运动后机器人已移动；请重新发送</translation>
        </message>
        <message>
            <source>emergency stop</source>
            <translation>急停</translation>
        </message>
        <message>
            <source>client heartbeat is back</source>
            <translation>客户端心跳已恢复</translation>
        </message>
        <message>
            <source>reset: re-initialising the bus (the drives stay disabled)</source>
            <translation>复位：正在重新初始化总线（驱动器保持未使能）</translation>
        </message>
        <message>
            <source>the motion worker thread ended</source>
            <translation>运动工作线程已结束</translation>
        </message>
        <message>
            <source>the motion process did not start within 30 s</source>
            <translation>运动进程未能在 30 秒内启动</translation>
        </message>
        <message>
            <source>the motion process closed its channel</source>
            <translation>运动进程关闭了通信通道</translation>
        </message>
        <message>
            <source>controller responding again</source>
            <translation>控制器已恢复响应</translation>
        </message>
        <message>
            <source>the wrist centre is on the J1 axis (shoulder singularity): jog J2 or J3 away first</source>
            <translation>腕部中心位于 J1 轴上（肩部奇异点）：请先点动 J2 或 J3 离开</translation>
        </message>
        <message>
            <source>near the elbow singularity (arm stretched)</source>
            <translation>接近肘部奇异点（手臂伸直）</translation>
        </message>
        <message>
            <source>the motion controller is not connected yet</source>
            <translation>运动控制器尚未连接</translation>
        </message>
        <message>
            <source>emergency stop pressed with no motion controller connected</source>
            <translation>未连接运动控制器时按下了急停</translation>
        </message>
        <message>
            <source>the motion process ended</source>
            <translation>运动进程已结束</translation>
        </message>
        <message>
            <source>connecting to the motion controller</source>
            <translation>正在连接运动控制器</translation>
        </message>
        <message>
            <source>the robot is in error stop ({0}): reset first</source>
            <translation>机器人处于错误停止（{0}）：请先复位</translation>
        </message>
        <message>
            <source>the operating mode follows the mode key switch (at {0}): turn the key</source>
            <translation>运行模式跟随模式钥匙开关（当前为 {0}）：请转动钥匙</translation>
        </message>
        <message>
            <source>already in {0}</source>
            <translation>已经处于 {0}</translation>
        </message>
        <message>
            <source>jog needs the group at standstill (it is {0})</source>
            <translation>点动需要机器人组静止（当前为 {0}）</translation>
        </message>
        <message>
            <source>J{0} is at its range limit {1} deg: jog it the other way</source>
            <translation>J{0} 已到达行程极限 {1} 度：请向反方向点动</translation>
        </message>
        <message>
            <source>no axis {0}: axes are 1 to 6</source>
            <translation>没有轴 {0}：轴号为 1 到 6</translation>
        </message>
        <message>
            <source>no Cartesian axis {0}: use X, Y, Z, A, B or C</source>
            <translation>没有笛卡尔轴 {0}：请使用 X、Y、Z、A、B 或 C</translation>
        </message>
        <message>
            <source>jog step {0} is not one of {1}</source>
            <translation>点动步长 {0} 不在 {1} 之中</translation>
        </message>
        <message>
            <source>a {0} deg step would take J{1} past its range limit {2} deg</source>
            <translation>{0} 度的步长会使 J{1} 超出行程极限 {2} 度</translation>
        </message>
        <message>
            <source>motion is not allowed in {0}</source>
            <translation>{0} 状态下不允许运动</translation>
        </message>
        <message>
            <source>homing needs the group at standstill (it is {0})</source>
            <translation>回原点需要机器人组静止（当前为 {0}）</translation>
        </message>
        <message>
            <source>no tool {0} (known: {1})</source>
            <translation>没有工具 {0}（已有：{1}）</translation>
        </message>
        <message>
            <source>no frame {0} (known: {1})</source>
            <translation>没有坐标系 {0}（已有：{1}）</translation>
        </message>
        <message>
            <source>the active {0} {1} cannot be deleted while moving</source>
            <translation>运动中不能删除当前的{0} {1}</translation>
        </message>
        <message>
            <source>already recording to {0}</source>
            <translation>已经在记录到 {0}</translation>
        </message>
        <message>
            <source>the coupling compensation is already {0}</source>
            <translation>耦合补偿已经是 {0}</translation>
        </message>
        <message>
            <source>the robot is still braking: {0} when it stands</source>
            <translation>机器人仍在制动：静止后再{0}</translation>
        </message>
        <message>
            <source>MANUAL mode: hold the enabling (hold-to-run) switch to {0}</source>
            <translation>手动模式：请按住使能（按住运行）开关以{0}</translation>
        </message>
        <message>
            <source>run from line {0}</source>
            <translation>从第 {0} 行运行</translation>
        </message>
        <message>
            <source>line {0}'s motion is paused on its path: stop the program first, then run it from the start</source>
            <translation>第 {0} 行的运动在路径上暂停：请先停止程序，然后从头运行</translation>
        </message>
        <message>
            <source>line {0}'s motion is paused on its path: stop the program first, then run from line {1}</source>
            <translation>第 {0} 行的运动在路径上暂停：请先停止程序，然后从第 {1} 行运行</translation>
        </message>
        <message>
            <source>MANUAL mode: hold the {0} in its middle position (it is {1})</source>
            <translation>手动模式：请将{0}保持在中间位（当前为 {1}）</translation>
        </message>
        <message>
            <source>unknown command {0}</source>
            <translation>未知命令 {0}</translation>
        </message>
        <message>
            <source>operating mode {0} (set by the {1})</source>
            <translation>运行模式 {0}（由{1}设定）</translation>
        </message>
        <message>
            <source>internal error while handling {0}: the robot is braking</source>
            <translation>处理 {0} 时发生内部错误：机器人正在制动</translation>
        </message>
        <message>
            <source>{0}: braking, drives will be disabled</source>
            <translation>{0}：正在制动，驱动器将被禁用</translation>
        </message>
        <message>
            <source>emergency stop: the {0} is open</source>
            <translation>急停：{0}断开</translation>
        </message>
        <message>
            <source>the {0} was pushed through (panic position): stopped</source>
            <translation>{0}被按到底（紧急位）：已停止</translation>
        </message>
        <message>
            <source>the {0} was turned to {1} while the robot moved: stopped</source>
            <translation>机器人运动时{0}被转到 {1}：已停止</translation>
        </message>
        <message>
            <source>{0}: jog stopping</source>
            <translation>{0}：点动正在停止</translation>
        </message>
        <message>
            <source>{0}: motion paused on its path (resume to continue)</source>
            <translation>{0}：运动在路径上暂停（继续以恢复）</translation>
        </message>
        <message>
            <source>the {0} is closed again: reset to go on</source>
            <translation>{0}已重新闭合：复位后继续</translation>
        </message>
        <message>
            <source>operating mode {0}</source>
            <translation>操作模式 {0}</translation>
        </message>
        <message>
            <source>DO{0} forced {1} by the operator</source>
            <translation>操作员将 DO{0} 强制为 {1}</translation>
        </message>
        <message>
            <source>controller lost: {0}</source>
            <translation>控制器丢失：{0}</translation>
        </message>
        <message>
            <source>the motion process ended (exit code {0})</source>
            <translation>运动进程已结束（退出码 {0}）</translation>
        </message>
        <message>
            <source>the motion worker did not start: {0}</source>
            <translation>运动工作线程未能启动：{0}</translation>
        </message>
        <message>
            <source>the motion process did not start (exit code {0})</source>
            <translation>运动进程未能启动（退出码 {0}）</translation>
        </message>
        <message>
            <source>controller not responding: no new status for {0} s</source>
            <translation>控制器无响应：{0} 秒内没有新的状态</translation>
        </message>
        <message>
            <source>the motion process did not start: {0}</source>
            <translation>运动进程未能启动：{0}</translation>
        </message>
        <message>
            <source>jog direction must be +1 or -1, not {0}</source>
            <translation>点动方向必须为 +1 或 -1，而不是 {0}</translation>
        </message>
        <message>
            <source>the wrist is singular (J5 = {0} deg): Cartesian jog is not possible here; jog J5 away from 0 first (joint jog)</source>
            <translation>腕部奇异（J5 = {0} 度）：此处无法笛卡尔点动；请先用关节点动使 J5 离开 0</translation>
        </message>
        <message>
            <source>the arm is stretched (elbow singularity, J3 = {0} deg): jog J3 away first</source>
            <translation>手臂伸直（肘部奇异点，J3 = {0} 度）：请先点动 J3 离开</translation>
        </message>
        <message>
            <source>near the wrist singularity (J5 = {0} deg)</source>
            <translation>接近腕部奇异点（J5 = {0} 度）</translation>
        </message>
        <message>
            <source>near the shoulder singularity ({0} mm from the J1 axis)</source>
            <translation>接近肩部奇异点（距 J1 轴 {0} mm）</translation>
        </message>
        <message>
            <source>J{0} within {1} deg of its range limit</source>
            <translation>J{0} 距行程极限不足 {1} 度</translation>
        </message>
        <message>
            <source>the motion controller did not start: {0}</source>
            <translation>运动控制器未能启动：{0}</translation>
        </message>
        <message>
            <source>no motion controller: {0}</source>
            <translation>没有运动控制器：{0}</translation>
        </message>
    </context>
</TS>
